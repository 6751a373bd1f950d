"""The peer codes the model is checked against: MoorPy's quasi-static catenaries (:mod:`.moorpy`) and MoorDyn v2's
lumped-mass dynamics (:mod:`.moordyn`)."""
