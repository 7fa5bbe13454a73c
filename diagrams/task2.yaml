description: "Study task 2 (start): a CUBE on C and a BASE on B"
objects:
- {name: cube1, type: cube, X_WO: {translation: [0.656, 0.25, 0.805]}}
- {name: base1, type: base, X_WO: {translation: [0.76, -0.01, 0.80]}}
