(define (domain iropro)
  (:requirements :strips :typing :negative-preconditions)
  (:types
    element - object
    obj position - element
    base cube roof - obj)
  (:predicates
    (clear ?x - element)
    (flat ?x - element)
    (on ?x ?y - element)
    (reaches_left ?e - element)
    (reaches_right ?e - element)
    (stackable ?x ?y - element)
    (thin ?x - element))
  ; program: move
  (:action move
    :parameters (?obj - obj ?from ?to - element)
    :precondition (and (clear ?obj) (clear ?to) (on ?obj ?from))
    :effect (and (clear ?from) (on ?obj ?to) (not (clear ?to)) (not (on ?obj ?from)))))
