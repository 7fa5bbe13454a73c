# Object types the system knows and the rules the state is built from (perception types
# what it sees with them; planning's static facts and domain types come from them). Each
# type's reference size is read from its model file (models/blocks/<type>.sdf, through
# iropro_drake.knowledge.blocks): the one source of block sizes. Seeded with the seed
# system's values.

# Parent of each type; `element` is the root. `obj` is the generic object type (shown to
# users as OBJECT; PDDL's built-in `object` is never used as a type name).
hierarchy:
  position: element
  obj: element
  cube: obj
  base: obj
  roof: obj
  small_disc: obj
  medium_disc: obj
  large_disc: obj

# The types the iRoPro planning domain declares from the start (its PDDL :types, written
# to planners/iropro-domain.pddl, is generated from these); the Tower of Hanoi adds the
# discs when it needs them.
domain_types: [position, obj, cube, base, roof]

# Typing: nearest reference size (Euclidean distance of sorted sizes) within
# `cutoff_m`, else `obj`. `sigma_m` is the size measurement noise used to turn distances
# into confidences; `obj` always gets `object_confidence`.
typing:
  cutoff_m: 0.011
  sigma_m: 0.004
  object_confidence: 0.25

# (flat e) and (thin o) hold for these types (and their subtypes).
flat: [cube, base, position, small_disc, medium_disc, large_disc]
thin: [cube, roof]

# (stackable o e): o may be put on e when some rule has o's type under `top` and e's
# type under `under`, and e's type is not under that rule's `except`.
stackable:
  - {top: [cube, roof], under: [element], except: [roof]}
  - {top: [base], under: [position, base]}
  - {top: [obj], under: [position]}
  # Hanoi: a disc only on a larger disc.
  - {top: [small_disc], under: [medium_disc, large_disc]}
  - {top: [medium_disc], under: [large_disc]}
