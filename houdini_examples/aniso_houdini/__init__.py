"""vdb_aniso_mesh in Houdini: the conversion and run logic, without `hou` (tested in tests/houdini).

cache_io: Houdini point arrays <-> our H5Part particle cache (h5py + numpy).
mesher:   vdb_aniso_mesh command line for one frame, run it, exit codes in words.
"""
