description: "Study task 1 (start): one BASE on C; the user teaches move by demonstration (C to B)"
objects:
- {name: base1, type: base, X_WO: {translation: [0.656, 0.25, 0.80]}}
