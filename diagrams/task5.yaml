description: "Study task 5 (start): a BASE stacked on a CUBE on M"
objects:
- {name: cube1, type: cube, X_WO: {translation: [0.656, -0.02, 0.805]}}
- {name: base1, type: base, X_WO: {translation: [0.656, -0.02, 0.85]}}
