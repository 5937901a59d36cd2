; Streams of the CoCo-TAMP household domain (SPEC section 6).
(define (stream coco-tamp)
  ; A placement pose for an object on a surface it may be put on (for place).
  (:stream sample-pose
    :inputs (?o ?s)
    :domain (Stackable ?o ?s)
    :outputs (?p)
    :certified (and (Pose ?o ?p) (Supported ?o ?p ?s)))

  ; A top grasp.
  (:stream sample-grasp
    :inputs (?o)
    :domain (Item ?o)
    :outputs (?g)
    :certified (Grasp ?o ?g))

  ; A base configuration from which the gripper reaches the pose with the grasp.
  (:stream inverse-kinematics
    :inputs (?o ?p ?g)
    :domain (and (Pose ?o ?p) (Grasp ?o ?g))
    :outputs (?q)
    :certified (and (BConf ?q) (Kin ?o ?p ?g ?q)))

  ; A collision-free base path (RRT-Connect, shortcut).
  (:stream plan-base-motion
    :inputs (?q1 ?q2)
    :domain (and (BConf ?q1) (BConf ?q2))
    :outputs (?t)
    :certified (and (BTraj ?t) (BaseMotion ?q1 ?t ?q2)))

  ; A candidate pose of an uncertain object on a surface, from the belief's
  ; particles, highest weight first. Not a placement (Supported): a particle may lie
  ; where another object stands.
  (:stream sample-bpose
    :inputs (?o ?s)
    :domain (and (Item ?o) (Surface ?s))
    :outputs (?pb)
    :certified (and (PoseB ?o ?pb ?s) (Pose ?o ?pb)))

  ; A base and head configuration from which the candidate pose is in view and not
  ; occluded: bearing random, distance U(0.5, 1.5) m, collision-free base.
  (:stream inverse-visibility
    :inputs (?o ?pb ?s)
    :domain (PoseB ?o ?pb ?s)
    :outputs (?bq ?hq ?ht)
    :certified (and (BConf ?bq) (HConf ?hq) (HTraj ?ht) (Vis ?o ?pb ?bq ?hq ?ht)))

  ; 1 + planar distance, metres.
  (:function (MoveCost ?q1 ?q2) (and (BConf ?q1) (BConf ?q2)))

  ; c_a / (bel(surface | room) · bel(room)), clipped.
  (:function (DetectCost ?o ?s ?r) (and (Item ?o) (InRoom ?s ?r))))
