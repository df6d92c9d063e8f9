"""File formats that build scene data: the course's scene files (both dialects),
mesh files (through trimesh) and the HW2 grader's key scripts."""
