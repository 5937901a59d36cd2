; Find an object whose room is uncertain: detect costs c / p (the self-loop MDP cost
; of SS-Replan and CoCo-TAMP), moving costs 1 + distance.
(define (domain belief-search)
  (:requirements :action-costs)
  (:predicates (item ?o) (room ?r) (conf ?q) (view ?r ?q) (at ?q) (found ?o))
  (:functions (total-cost) (MoveCost ?q1 ?q2) (DetectCost ?o ?r))
  (:action move :parameters (?q1 ?q2)
    :precondition (and (at ?q1) (conf ?q2))
    :effect (and (at ?q2) (not (at ?q1)) (increase (total-cost) (MoveCost ?q1 ?q2))))
  (:action detect :parameters (?o ?r ?q)
    :precondition (and (item ?o) (room ?r) (view ?r ?q) (at ?q) (not (found ?o)))
    :effect (and (found ?o) (increase (total-cost) (DetectCost ?o ?r)))))
