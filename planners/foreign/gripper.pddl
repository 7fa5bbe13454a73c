; a domain we did not write: constants, 0-ary predicate, mixed case
(define (domain Gripper-Like)
  (:requirements :strips :typing :negative-preconditions)
  (:types room ball - thing gripper)
  (:constants left right - gripper)
  (:predicates (at ?b - ball ?r - room) (free ?g - gripper) (carry ?b - ball ?g - gripper)
               (at-robby ?r - room) (lights-on))
  (:action PICK
    :parameters (?b - ball ?r - room ?g - gripper)
    :precondition (and (at ?b ?r) (at-robby ?r) (free ?g) (lights-on) (not (carry ?b ?g)))
    :effect (and (carry ?b ?g) (not (at ?b ?r)) (not (free ?g))))
  (:action switch :parameters () :precondition (not (lights-on)) :effect (lights-on)))
