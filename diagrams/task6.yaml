description: "Study task 6 (start): a ROOF on C and a BASE on B (the claw reaches C and M)"
objects:
- {name: roof1, type: roof, X_WO: {translation: [0.656, 0.25, 0.805]}}
- {name: base1, type: base, X_WO: {translation: [0.76, -0.01, 0.80]}}
