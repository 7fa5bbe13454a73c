description: "Study task 3 (start): BASEs on B and A, a ROOF on C; only M is free (the suction reaches A)"
objects:
- {name: base1, type: base, X_WO: {translation: [0.76, -0.01, 0.80]}}
- {name: base2, type: base, X_WO: {translation: [0.656, -0.33, 0.80]}}
- {name: roof1, type: roof, X_WO: {translation: [0.656, 0.25, 0.805]}}
