# Problems without a plan, or with a wrong plan, and the cause the explanation must name.
# Read by tests/test_planning_explain.py.
#
# domain:   study:N  the user's domain after study task N (planning/study.py), with the
#                    reach the system adds (the left arm's claw does not reach A)
#           stage:S  a stage of tests/planning_domains.py (no reach)
# edits:    [operation, args...] of planning.edits applied to it first; `narrow` sets a
#           parameter's type by hand (what the GUI's set_type allows)
# stacks:   the scene, bottom to top on each position; goals: PDDL literals
# plan:     a plan the user calls wrong (then the explanation says what it breaks)
# expected: the stacks a plan expected, when the camera sees `stacks` instead
# history:  the user's own edits to the actions ([operation, args...]); none is undone
# unreached: reach facts taken out of the study's reach ({predicate: [landmarks]})
# cause:    words the first hint (after the camera's) must contain, all of them
# never:    words no hint may contain
# group:    what the user can do about the top suggestion (excuses.UserCan)
# edited:   (action, parameter) pairs the top suggestion changes, exactly

- name: "a house on A moved to C: only the claw lifts the roof and it does not reach A"
  domain: study:8
  stacks: {posa: [base1, cube1, roof1]}
  goals: ["(on base1 posc)", "(on cube1 base1)", "(on roof1 cube1)"]
  cause: [only claw_move, left arm cannot reach position A, "move ROOF1, CUBE1 and BASE1", "position B, C or M"]
  never: [already true]
  group: move-blocks

- name: "the roof off a house on A"
  domain: study:8
  stacks: {posa: [base1, cube1, roof1], posb: [base2]}
  goals: ["(on roof1 posb)"]
  cause: [only claw_move, left arm cannot reach position A]
  group: move-blocks

- name: "a house with the roof on A and the cube where the suction does not reach"
  domain: study:8
  stacks: {posc: [base1], posb: [cube1], posa: [roof1]}
  unreached: {reaches_right: [posb, cube1]}
  goals: ["(on cube1 base1)", "(on roof1 cube1)"]
  cause: [left arm cannot reach position A, "Also, change claw_move (one change)", from ROOF to OBJECT]
  group: move-blocks

- name: "a roof alone on A to M (a roof-capable claw beside a suction that needs flat)"
  domain: study:8
  stacks: {posa: [roof1], posb: [base1]}
  goals: ["(on roof1 posm)"]
  cause: [only claw_move (the left arm) can lift ROOF1, left arm cannot reach position A]
  never: [flat]
  group: move-blocks

- name: "a BASE on a CUBE"
  domain: study:8
  stacks: {posb: [base1], posc: [cube1]}
  goals: ["(on base1 cube1)"]
  cause: [a BASE may not stand on a CUBE, BASE1 cannot be stacked on CUBE1]
  never: [ROOF]
  group: change-goal

- name: "a BASE on a CUBE with an action that moves cubes only: the rule, not wider types"
  domain: study:1
  stacks: {posb: [base1], posc: [cube1]}
  goals: ["(on base1 cube1)"]
  cause: [a BASE may not stand on a CUBE, BASE1 cannot be stacked on CUBE1, Choose another goal]
  never: [Change move, OBJECT, ELEMENT]

- name: "a CUBE on a ROOF"
  domain: study:8
  stacks: {posb: [roof1], posc: [cube1]}
  goals: ["(on cube1 roof1)"]
  cause: [a CUBE may not stand on a ROOF, CUBE1 cannot be stacked on ROOF1]
  never: [never hold at the same time]
  group: change-goal

- name: "a BASE on a ROOF beside a goal that can be reached"
  domain: study:8
  stacks: {posb: [base1], posc: [cube1], posm: [roof1]}
  goals: ["(on cube1 base1)", "(on base1 roof1)"]
  cause: [a BASE may not stand on a ROOF]
  group: change-goal

- name: "a large disc on a small one (Hanoi's rule)"
  domain: study:8
  edits: [[add_types, hanoi]]
  stacks: {posa: [small_disc1], posb: [large_disc1]}
  goals: ["(on large_disc1 small_disc1)"]
  cause: [a LARGE_DISC may not stand on a SMALL_DISC]
  group: change-goal

- name: "task 7 after task 6 (the claw's ?to, not the suction's flat)"
  domain: study:6
  stacks: {posc: [roof1], posm: [cube1]}
  goals: ["(on roof1 cube1)"]
  history: [[set_type, move, "?obj", OBJECT, BASE], [set_type, move, "?to", ELEMENT, POSITION], [add_precondition, move, "(stackable ?obj ?to)"]]
  cause: [Change claw_move, "third parameter (?to)", POSITION to ELEMENT]
  never: [flat, suction cup can hold]
  group: edit-action
  edited: [[claw_move, "?to"]]

- name: "a roof with only the suction taught (the cup cannot hold it)"
  domain: study:5
  stacks: {posc: [roof1], posb: [base1]}
  goals: ["(on roof1 posm)"]
  cause: ["the suction cup cannot hold ROOF1: its top has a ridge", "only the claw can"]
  never: [ROOF1 is flat, Remove or change]

- name: "task 4 after task 3 (two edits on move, one suggestion)"
  domain: study:3
  stacks: {posc: [cube1], posm: [base1]}
  goals: ["(on cube1 base1)"]
  cause: [Change move, 2 changes, "(?obj) from BASE to OBJECT", "(?to) from POSITION to ELEMENT"]
  group: edit-action
  edited: [[move, "?obj"], [move, "?to"]]

- name: "a CUBE with a move taught on a BASE"
  domain: study:1
  stacks: {posc: [cube1]}
  goals: ["(on cube1 posb)"]
  cause: [Change move, "(?obj) from BASE to OBJECT", take CUBE1]
  group: edit-action
  edited: [[move, "?obj"]]

- name: "missing type (the scene has no CUBE for a CUBE-only move)"
  domain: stage:move_cube
  stacks: {posa: [base1], posb: [base2]}
  goals: ["(on base1 posc)"]
  cause: ["(?obj) from CUBE to OBJECT", take BASE1]
  group: edit-action
  edited: [[move, "?obj"]]

- name: "a parameter too narrow (?to only positions)"
  domain: stage:move_obj
  stacks: {posc: [cube1], posm: [base1]}
  goals: ["(on cube1 base1)"]
  cause: ["(?to) from POSITION to ELEMENT", take BASE1]
  group: edit-action
  edited: [[move, "?to"]]

- name: "a parameter too narrow (?from only positions)"
  domain: stage:move_cube
  stacks: {posa: [base1, cube1]}
  goals: ["(on cube1 posb)"]
  cause: ["(?from) from POSITION to ELEMENT"]
  group: edit-action
  edited: [[move, "?from"]]

- name: "two edits needed (?from and ?to)"
  domain: stage:move_cube
  stacks: {posa: [base2, cube1], posm: [base1]}
  goals: ["(on cube1 base1)"]
  cause: [2 changes, "(?from) from POSITION to ELEMENT", "(?to) from POSITION to ELEMENT"]
  group: edit-action
  edited: [[move, "?from"], [move, "?to"]]

- name: "two edits needed (?obj and ?to) on a CUBE-only move"
  domain: stage:move_cube
  stacks: {posa: [base2], posb: [base1]}
  goals: ["(on base1 base2)"]
  cause: [2 changes, "(?obj) from CUBE to OBJECT", "(?to) from POSITION to ELEMENT"]
  group: edit-action
  edited: [[move, "?obj"], [move, "?to"]]

- name: "task 7 on the test stages (the claw's ?to)"
  domain: stage:claw
  stacks: {posc: [roof1], posm: [cube1]}
  goals: ["(on roof1 cube1)"]
  cause: [Change claw_move, "(?to) from POSITION to ELEMENT"]
  never: [flat]
  group: edit-action
  edited: [[claw_move, "?to"]]

- name: "the user narrowed the suction's ?obj; the claw is offered instead"
  domain: study:6
  edits: [[narrow, move, "?obj", base]]
  stacks: {posc: [cube1]}
  goals: ["(on cube1 posb)"]
  history: [[set_type, move, "?obj", BASE]]
  cause: [Change claw_move, "(?obj) from ROOF to OBJECT"]
  group: edit-action
  edited: [[claw_move, "?obj"]]

- name: "knocked aside onto A, the camera's words first, then the reach"
  domain: study:8
  expected: {posb: [base1, cube1, roof1]}
  stacks: {posb: [base1, cube1], posa: [roof1]}
  goals: ["(on cube1 base1)", "(on roof1 cube1)"]
  camera: ["ROOF1 is on position A, but it should be on CUBE1"]
  cause: [only claw_move, left arm cannot reach position A]
  never: [already true, Remove or change]
  group: move-blocks

- name: "knocked aside but a plan still exists"
  domain: study:8
  expected: {posb: [base1, cube1], posc: [roof1]}
  stacks: {posb: [base1], posm: [cube1], posc: [roof1]}
  goals: ["(on cube1 base1)", "(on roof1 cube1)"]
  camera: ["CUBE1 is on position M, but it should be on BASE1"]
  cause: [A plan of 2 steps exists]
  never: [already true]

- name: "wrong plan - swapping bases through a target that is not clear"
  domain: stage:move_obj
  edits: [[remove_precondition, move, "(clear ?to)"], [remove_effect, move, "(clear ?to)", false]]
  stacks: {posa: [base2], posb: [base1], posc: [roof1]}
  goals: ["(on base1 posa)", "(on base2 posb)"]
  plan: ["(move base2 posa posb)", "(move base1 posb posa)"]
  cause: [step 1, puts BASE2 on position B while BASE1 is still there, "(clear ?to)"]
  group: edit-action

- name: "wrong plan - a CUBE put on a ROOF"
  domain: study:8
  edits: [[remove_precondition, move, "(stackable ?obj ?to)"]]
  stacks: {posa: [cube2], posb: [roof1], posc: [cube1], posm: [base1, roof2]}
  goals: ["(clear posa)"]
  plan: ["(move cube2 posa roof1)"]
  cause: [puts CUBE2 on ROOF1, nothing may stand on ROOF1, "(stackable ?obj ?to)"]
  group: edit-action

- name: "wrong plan - a BASE moved with a CUBE on it"
  domain: study:8
  edits: [[remove_precondition, move, "(clear ?obj)"]]
  stacks: {posb: [base1, cube1]}
  goals: ["(on base1 posm)"]
  plan: ["(move base1 posb posm)"]
  cause: [moves BASE1 while CUBE1 is on it, "(clear ?obj)"]
  group: edit-action

- name: "wrong plan - two conditions missing from one action, all at once"
  domain: study:8
  edits: [[remove_precondition, move, "(clear ?to)"], [remove_effect, move, "(clear ?to)", false], [remove_precondition, move, "(stackable ?obj ?to)"]]
  stacks: {posa: [cube1], posb: [base1, cube2], posc: [roof1]}
  goals: ["(on cube1 base1)"]
  plan: ["(move cube1 posa base1)", "(move cube2 base1 roof1)"]
  cause: ["Add to move, all at once", "(clear ?to)", "(stackable ?obj ?to)"]
  group: edit-action

- name: "wrong plan - the claw puts a roof where a cube stands"
  domain: study:8
  edits: [[remove_precondition, claw_move, "(clear ?to)"], [remove_effect, claw_move, "(clear ?to)", false]]
  stacks: {posb: [base1, cube1], posc: [roof1]}
  goals: ["(on roof1 base1)"]
  plan: ["(claw_move roof1 posc base1)"]
  cause: [puts ROOF1 on BASE1 while CUBE1 is still there, claw_move]
  group: edit-action
