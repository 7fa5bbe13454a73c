description: "Study task 4 (start): a BASE on M and a CUBE on C"
objects:
- {name: base1, type: base, X_WO: {translation: [0.656, -0.02, 0.80]}}
- {name: cube1, type: cube, X_WO: {translation: [0.656, 0.25, 0.805]}}
