"""The path tracer, backend-neutral: its options (:mod:`.options`), light tables in
numpy (:mod:`.lights`), capability list (:mod:`.capabilities`), the optional
denoiser (:mod:`.denoise`) and the tracer that runs the GL layer's compute program
pass by pass (:mod:`.tracer`). It draws from the ray tracer's scene buffers
(:mod:`renderer.render.raytrace.buffers`)."""
