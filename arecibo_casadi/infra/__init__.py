"""Infrastructure that no physics needs: what produced a result (:mod:`.provenance`), the stores of built and
compiled CasADi Functions (:mod:`.fncache`, :mod:`.jit`), Ctrl-C (:mod:`.interrupt`) and run-size estimates
(:mod:`.budget`)."""
