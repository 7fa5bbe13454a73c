description: "Study task 6 (start): two CUBEs on C and A and a BASE on B"
objects:
- {name: cube1, type: cube, X_WO: {translation: [0.656, 0.25, 0.805]}}
- {name: cube2, type: cube, X_WO: {translation: [0.656, -0.33, 0.805]}}
- {name: base1, type: base, X_WO: {translation: [0.76, -0.01, 0.80]}}
