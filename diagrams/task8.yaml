description: "Study task 8 (house building, start): a BASE on B, a CUBE on A, a ROOF on C, apart"
objects:
- {name: base1, type: base, X_WO: {translation: [0.76, -0.01, 0.80]}}
- {name: cube1, type: cube, X_WO: {translation: [0.656, -0.33, 0.805]}}
- {name: roof1, type: roof, X_WO: {translation: [0.656, 0.25, 0.805]}}
