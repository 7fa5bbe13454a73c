; The partial iRoPro domain: the types and predicates perception reports. Taught actions
; are added to it. The generic object type is written obj (PDDL's own root type is
; called object); users see it as OBJECT.
(define (domain iropro)
  (:requirements :strips :typing :negative-preconditions)
  (:types
    element - object
    obj position - element
    base cube roof - obj)
  (:predicates
    (clear ?x - element)
    (flat ?x - element)
    (on ?x - element ?y - element)
    (stackable ?x - element ?y - element)
    (thin ?x - element)))
