description: "Study task 7 (start): a ROOF on C, a CUBE on B, a BASE on A"
objects:
- {name: roof1, type: roof, X_WO: {translation: [0.656, 0.25, 0.805]}}
- {name: cube1, type: cube, X_WO: {translation: [0.76, -0.01, 0.805]}}
- {name: base1, type: base, X_WO: {translation: [0.656, -0.33, 0.80]}}
