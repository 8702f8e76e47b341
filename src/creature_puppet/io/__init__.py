"""File formats (pipeline stage: at the edges): read and write BVH, glTF/GLB and 15-joint
performer files, joint maps, the assets a spec names, the model container; convert to the
conventions of :mod:`creature_puppet.core` right after loading.

What lives here
    :mod:`.bvh`, :mod:`.gltf`, :mod:`.performer` (JSON, CSV, Kinect v1), :mod:`.jointmap`,
    :mod:`.assets` (a spec's data), :mod:`.archive` (the ``.puppet`` container: JSON + npz),
    :mod:`.files` (atomic writes, strict JSON data), :mod:`.info` (facts for ``info``).

What it may import
    numpy, pygltflib (inside the glTF functions) and the standard library; from
    ``creature_puppet`` only :mod:`~creature_puppet.core` and :mod:`~creature_puppet.config`.
    Never the stages that compute (features, mapping, classify, graph, runtime) or those above
    them; no stage below runtime imports io (they take arrays and dataclasses).
"""
