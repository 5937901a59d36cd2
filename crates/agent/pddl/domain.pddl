; The CoCo-TAMP household domain (the seed's appendix A; SPEC section 6), in
; PDDLStream syntax: the robot moves its base, detects the target at a candidate pose
; drawn from its belief, picks it once located, and places it on the goal surface.
; Continuous values (poses, grasps, base and head configurations, trajectories) are
; produced by the streams of stream.pddl.
(define (domain coco-tamp)
  (:requirements :strips :negative-preconditions :derived-predicates :action-costs)
  (:predicates
    ; Static kinds.
    (Item ?o) (Surface ?s) (Room ?r) (InRoom ?s ?r) (Stackable ?o ?s)
    ; Stream-certified facts.
    (Pose ?o ?p) (Supported ?o ?p ?s) (PoseB ?o ?p ?s) (Grasp ?o ?g)
    (BConf ?q) (HConf ?hq) (HTraj ?ht) (BTraj ?t)
    (Kin ?o ?p ?g ?q) (BaseMotion ?q1 ?t ?q2) (Vis ?o ?p ?q ?hq ?ht)
    ; Fluents.
    (AtPose ?o ?p) (AtGrasp ?o ?g) (AtBConf ?q) (HandEmpty) (Uncertain ?o)
    ; Derived.
    (On ?o ?s) (Holding ?o))
  (:functions (total-cost) (MoveCost ?q1 ?q2) (DetectCost ?o ?s ?r))

  (:action move_base
    :parameters (?q1 ?t ?q2)
    :precondition (and (BaseMotion ?q1 ?t ?q2) (AtBConf ?q1))
    :effect (and (AtBConf ?q2) (not (AtBConf ?q1))
                 (increase (total-cost) (MoveCost ?q1 ?q2))))

  (:action pick
    :parameters (?o ?p ?g ?q)
    :precondition (and (Kin ?o ?p ?g ?q) (AtPose ?o ?p) (HandEmpty) (AtBConf ?q)
                       (not (Uncertain ?o)))
    :effect (and (AtGrasp ?o ?g) (not (AtPose ?o ?p)) (not (HandEmpty))))

  (:action place
    :parameters (?o ?p ?g ?q ?s)
    :precondition (and (Kin ?o ?p ?g ?q) (Supported ?o ?p ?s) (AtGrasp ?o ?g)
                       (AtBConf ?q))
    :effect (and (AtPose ?o ?p) (HandEmpty) (not (AtGrasp ?o ?g))))

  ; Looking at a candidate pose: after it the object counts as located there (the
  ; executive replans on what was really seen).
  (:action detect
    :parameters (?o ?s ?r ?pb ?bq ?hq ?ht)
    :precondition (and (Item ?o) (Uncertain ?o) (InRoom ?s ?r) (PoseB ?o ?pb ?s)
                       (Vis ?o ?pb ?bq ?hq ?ht) (AtBConf ?bq))
    :effect (and (AtPose ?o ?pb) (not (Uncertain ?o))
                 (increase (total-cost) (DetectCost ?o ?s ?r))))

  (:derived (On ?o ?s)
    (exists (?p) (and (Supported ?o ?p ?s) (AtPose ?o ?p))))

  (:derived (Holding ?o)
    (exists (?g) (AtGrasp ?o ?g))))
