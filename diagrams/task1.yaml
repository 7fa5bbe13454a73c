description: "Study task 1 (start): one CUBE on C"
objects:
- {name: cube1, type: cube, X_WO: {translation: [0.656, 0.25, 0.805]}}
