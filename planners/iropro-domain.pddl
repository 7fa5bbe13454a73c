; The partial iRoPro domain: the types and predicates perception reports. Taught actions
; are added to it. The generic object type is written obj (PDDL's own root type is
; called object); users see it as OBJECT. reaches_<arm> (one per arm) are worked out by
; the robot (inverse kinematics) for each landmark, claw_can_hold / suction_can_hold from
; the grippers' geometry and the block models; the system adds them to taught actions.
; Generated (python -m iropro_drake.planning.benchmarks): the types from
; iropro_drake/knowledge/types.yaml, the predicates from iropro_drake/planning/problems.py.
(define (domain iropro)
  (:requirements :strips :typing :negative-preconditions)
  (:types
    element - object
    obj position - element
    base cube roof - obj)
  (:predicates
    (claw_can_hold ?o - obj)
    (clear ?x - element)
    (flat ?x - element)
    (on ?x ?y - element)
    (reaches_left ?e - element)
    (reaches_right ?e - element)
    (stackable ?x ?y - element)
    (suction_can_hold ?o - obj)
    (thin ?x - element)))
