(define (domain iropro)
  (:requirements :strips :typing :negative-preconditions :conditional-effects)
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
    (thin ?x - element))
  ; program: claw_move
  (:action claw_move
    :parameters (?obj - roof ?from ?to - element)
    :precondition (and (claw_can_hold ?obj) (clear ?obj) (clear ?to) (on ?obj ?from) (reaches_left ?obj) (reaches_left ?to) (stackable ?obj ?to))
    :effect (and (clear ?from) (on ?obj ?to) (not (clear ?to)) (not (on ?obj ?from)) (when (reaches_left ?to) (reaches_left ?obj)) (when (reaches_right ?to) (reaches_right ?obj)) (when (not (reaches_left ?to)) (not (reaches_left ?obj))) (when (not (reaches_right ?to)) (not (reaches_right ?obj)))))
  ; program: move
  (:action move
    :parameters (?obj - obj ?from ?to - element)
    :precondition (and (clear ?obj) (clear ?to) (on ?obj ?from) (reaches_right ?obj) (reaches_right ?to) (stackable ?obj ?to) (suction_can_hold ?obj))
    :effect (and (clear ?from) (on ?obj ?to) (not (clear ?to)) (not (on ?obj ?from)) (when (reaches_left ?to) (reaches_left ?obj)) (when (reaches_right ?to) (reaches_right ?obj)) (when (not (reaches_left ?to)) (not (reaches_left ?obj))) (when (not (reaches_right ?to)) (not (reaches_right ?obj))))))
