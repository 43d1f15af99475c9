"""The luffing-boom problem itself, below every model that solves it (ancf, meshes, reference, verify):

- problem/boom.py: the boom (geometry, material, supports, loads), its checks, the boom frame;
- problem/luffing.py: the luffing motions phi(t) of BENCHMARK.md section 5;
- problem/checks.py: the value checks of every input (a solid job, a campaign file);
- problem/files.py: the one atomic file writer.

It imports nothing of this project.
"""
