"""Pure numpy matrix math, exactly as OpenGL and GLU define it: the transforms
(``translate``, ``rotate``, ``look_at``, ``perspective``, ``project`` ...) and the
matrix stack. Needs no OpenGL and imports nothing else of the package but errors."""
