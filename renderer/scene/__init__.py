"""Scene data, plain Python and numpy, no OpenGL: meshes and shapes, materials,
lights, textures, cameras and the scene graph that places them."""
