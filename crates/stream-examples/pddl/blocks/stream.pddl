(define (stream blocks-streams)
  (:stream placeable :inputs (?x ?y) :domain (and (block ?x) (block ?y))
    :certified (placeable ?x ?y)))
