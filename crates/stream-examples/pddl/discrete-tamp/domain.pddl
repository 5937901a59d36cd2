; Discrete TAMP on a grid (after PDDLStream's discrete_tamp): blocks stand on the
; cells of a 6 × 3 table; the robot moves along the table's front edge and reaches the
; column in front of it. Reach configurations, motions and collision tests are
; streams; a cell is unsafe to place on while another block stands there.
(define (domain discrete-tamp)
  (:requirements :adl :derived-predicates :action-costs)
  (:predicates (Block ?b) (Pose ?p) (Conf ?q) (Traj ?t) (Kin ?q ?p) (Motion ?q1 ?t ?q2)
               (CFree ?p1 ?p2) (AtPose ?b ?p) (Holding ?b) (AtConf ?q) (HandEmpty)
               (Unsafe ?p))
  (:functions (total-cost) (Distance ?q1 ?q2))
  (:derived (Unsafe ?p)
    (exists (?b ?p2) (and (Pose ?p) (AtPose ?b ?p2) (not (CFree ?p ?p2)))))
  (:action move :parameters (?q1 ?t ?q2)
    :precondition (and (AtConf ?q1) (Motion ?q1 ?t ?q2))
    :effect (and (AtConf ?q2) (not (AtConf ?q1)) (increase (total-cost) (Distance ?q1 ?q2))))
  (:action pick :parameters (?b ?p ?q)
    :precondition (and (Block ?b) (Kin ?q ?p) (AtConf ?q) (AtPose ?b ?p) (HandEmpty))
    :effect (and (Holding ?b) (not (AtPose ?b ?p)) (not (HandEmpty)) (increase (total-cost) 1)))
  (:action place :parameters (?b ?p ?q)
    :precondition (and (Kin ?q ?p) (AtConf ?q) (Holding ?b) (not (Unsafe ?p)))
    :effect (and (AtPose ?b ?p) (HandEmpty) (not (Holding ?b)) (increase (total-cost) 1))))
