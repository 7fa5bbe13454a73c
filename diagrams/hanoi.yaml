description: "Tower of Hanoi: three discs stacked on C (largest at the bottom); pegs C, M, B (both arms reach all three); a BASE on A, where no disc may go, keeps it a three-peg puzzle"
objects:
- {name: large_disc1, type: large_disc, X_WO: {translation: [0.656, 0.25, 0.79]}}
- {name: medium_disc1, type: medium_disc, X_WO: {translation: [0.656, 0.25, 0.81]}}
- {name: small_disc1, type: small_disc, X_WO: {translation: [0.656, 0.25, 0.83]}}
- {name: base1, type: base, X_WO: {translation: [0.656, -0.33, 0.80]}}
