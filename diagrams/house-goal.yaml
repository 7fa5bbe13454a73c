description: "Study task 8 (house building, the end arrangement shown as its goal): the CUBE on the BASE on B, the ROOF on the CUBE (iropro solve task8 --goal-scene house-goal)"
objects:
- {name: base1, type: base, X_WO: {translation: [0.76, -0.01, 0.80]}}
- {name: cube1, type: cube, X_WO: {translation: [0.76, -0.01, 0.845]}}
- {name: roof1, type: roof, X_WO: {translation: [0.76, -0.01, 0.895]}}
