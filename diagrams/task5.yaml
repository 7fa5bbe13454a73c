description: "Study task 5 (start): CUBEs on C and A, a ROOF on B, a ROOF across a BASE on M"
objects:
- {name: cube1, type: cube, X_WO: {translation: [0.656, 0.25, 0.805]}}
- {name: cube2, type: cube, X_WO: {translation: [0.656, -0.33, 0.805]}}
- {name: roof1, type: roof, X_WO: {translation: [0.76, -0.01, 0.805]}}
- {name: base1, type: base, X_WO: {translation: [0.656, -0.02, 0.80]}}
# Across the base (ridge along x): perception does not type a roof standing along a base
# (ridge along the base's long side), see docs/study-tasks.md.
- {name: roof2, type: roof, X_WO: {translation: [0.656, -0.02, 0.845], rotation: !Rpy {deg: [0, 0, 90]}}}
