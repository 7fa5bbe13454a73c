description: "Study task 3 (start): two BASEs on A and B, M free (suction reaches A)"
objects:
- {name: base1, type: base, X_WO: {translation: [0.656, -0.33, 0.80]}}
- {name: base2, type: base, X_WO: {translation: [0.76, -0.01, 0.80]}}
