"""The ray tracer, backend-neutral: the GPU buffers of a scene in numpy
(:mod:`.buffers`) and the tracer that fills them and runs the GL layer's compute
program tile by tile (:mod:`.tracer`)."""
