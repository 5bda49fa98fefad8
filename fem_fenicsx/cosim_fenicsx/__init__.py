"""cosim_fenicsx: the FEM tool partner of the cosim coupling written on FEniCSx (dolfinx 0.5),
independent of fem_solver: it speaks docs/protocol.md over pyzmq and FlatBuffers."""

__version__ = "0.1.0"
