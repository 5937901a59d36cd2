(define (stream discrete-tamp)
  ; The robot's place in front of a cell's column.
  (:stream inverse-kinematics :inputs (?p) :domain (Pose ?p) :outputs (?q)
    :certified (and (Conf ?q) (Kin ?q ?p)))
  ; A straight run along the front edge.
  (:stream plan-motion :inputs (?q1 ?q2) :domain (and (Conf ?q1) (Conf ?q2)) :outputs (?t)
    :certified (and (Traj ?t) (Motion ?q1 ?t ?q2)))
  ; Two cells do not collide when they differ.
  (:stream test-cfree :inputs (?p1 ?p2) :domain (and (Pose ?p1) (Pose ?p2))
    :certified (CFree ?p1 ?p2))
  ; 1 + cells driven.
  (:function (Distance ?q1 ?q2) (and (Conf ?q1) (Conf ?q2))))
