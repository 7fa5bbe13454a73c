description: "Tower of Hanoi: three discs stacked on C (largest at the bottom); pegs C, M, B (both arms reach all three)"
objects:
- {name: disc3, type: disc3, X_WO: {translation: [0.656, 0.25, 0.79]}}
- {name: disc2, type: disc2, X_WO: {translation: [0.656, 0.25, 0.81]}}
- {name: disc1, type: disc1, X_WO: {translation: [0.656, 0.25, 0.83]}}
