; written elsewhere: upper case, comments, a constant used in the goal
(define (problem Fetch)
  (:domain GRIPPER-like)
  (:objects kitchen hall - room b1 - ball)
  (:init (at b1 kitchen) (at-robby kitchen) (free left))
  (:goal (and (carry b1 LEFT))))
