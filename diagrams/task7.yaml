description: "Study task 7 (start): a CUBE on M and a ROOF on C (the claw reaches both)"
objects:
- {name: cube1, type: cube, X_WO: {translation: [0.656, -0.02, 0.805]}}
- {name: roof1, type: roof, X_WO: {translation: [0.656, 0.25, 0.805]}}
