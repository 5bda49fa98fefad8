"""The tool's heat conduction on dolfinx: the mesh from the MSH arrays, P1 space, facet tags from
the physical groups, UFL forms of capacity, conduction and convection assembled into PETSc, the
protocol's per-segment contact terms added into the same sparsity, and the theta scheme (or
forward Euler with lumped mass) solved by PETSc's direct LU."""

from __future__ import annotations

import numpy as np
import petsc4py

# PETSc's own signal handler would take SIGHUP, SIGTERM and others when PETSc starts (and end the
# process by MPI_Abort, exit 59, with no Abort to the partner and no summary): the stop signals
# are the partner's (stop.py), a crash keeps its default action.
petsc4py.init(["-no_signal_handler"])
import ufl  # noqa: E402
from mpi4py import MPI  # noqa: E402
from petsc4py import PETSc  # noqa: E402

import dolfinx  # noqa: E402
import dolfinx.fem.petsc  # noqa: E402

from .boundary import Boundary, segments_in
from .config import ToolSettings
from .errors import InputError, InternalError, NumericalError
from .msh import MshMesh


class ToolModel:
    def __init__(self, settings: ToolSettings, mesh: MshMesh, boundary: Boundary):
        if MPI.COMM_WORLD.size != 1:
            raise InputError(f"the FEniCSx partner runs on one MPI rank, started on {MPI.COMM_WORLD.size}")
        self.settings, self.msh, self.boundary = settings, mesh, boundary
        domain = ufl.Mesh(ufl.VectorElement("Lagrange", ufl.triangle, 1))
        self.mesh = dolfinx.mesh.create_mesh(MPI.COMM_WORLD, mesh.triangles, mesh.points, domain)
        self.V = dolfinx.fem.FunctionSpace(self.mesh, ("Lagrange", 1))
        self.dof_of_node = self._node_to_dof_map()
        self.facet_of_segment = self._segment_facets()
        s = settings
        self.boundary_dofs = self.dof_of_node[boundary.node_index]
        seg = boundary.segments
        self.segment_dofs = np.stack([self.boundary_dofs[seg[:, 0]], self.boundary_dofs[seg[:, 1]]], axis=1)

        dirichlet_mask = segments_in(boundary, s.dirichlet_groups)
        nodes = np.unique(seg[dirichlet_mask].ravel())
        self.dirichlet_dofs = np.asarray(self.boundary_dofs[nodes], dtype=np.int32)
        self.free = np.ones(self.V.dofmap.index_map.size_local, dtype=bool)
        self.free[self.dirichlet_dofs] = False

        # Facet tags: value e + 1 on the facets of convection entry e.
        facets, values = [], []
        for e, entry in enumerate(s.convection):
            chosen = np.flatnonzero(segments_in(boundary, entry.groups))
            facets += list(self.facet_of_segment[chosen])
            values += [e + 1] * len(chosen)
        if len(set(facets)) != len(facets):
            raise InputError("fem.boundary.convection: a boundary edge is in two convection entries")
        order = np.argsort(facets) if facets else np.zeros(0, dtype=np.int64)
        tags = dolfinx.mesh.meshtags(self.mesh, 1, np.asarray(facets, dtype=np.int32)[order],
                                     np.asarray(values, dtype=np.int32)[order])
        ds = ufl.Measure("ds", domain=self.mesh, subdomain_data=tags)

        u, v = ufl.TrialFunction(self.V), ufl.TestFunction(self.V)
        capacity = dolfinx.fem.Constant(self.mesh, PETSc.ScalarType(s.density * s.specific_heat))
        conductivity = dolfinx.fem.Constant(self.mesh, PETSc.ScalarType(s.conductivity))
        # The name is a C identifier: FFCx writes it into the generated form code.
        self.T = dolfinx.fem.Function(self.V, name="temperature")
        mass_form = capacity * u * v * ufl.dx
        stiffness_form = conductivity * ufl.inner(ufl.grad(u), ufl.grad(v)) * ufl.dx
        self.energy_form = dolfinx.fem.form(capacity * self.T * ufl.dx)

        self.M = self._matrix(mass_form)
        self.K = self._matrix(stiffness_form)
        self.lumped = self.M.getRowSum()  # P1: the row sums of the consistent mass (rho cp A/3)
        if s.lumped_mass:
            self.M.zeroEntries()
            self.M.setDiagonal(self.lumped)
            self.M.assemble()
        self.A_fixed = self.K.copy()  # K + convection: the part that does not change per window
        self.F_fixed = self.A_fixed.createVecLeft()
        self.F_fixed.set(0.0)
        if s.convection:
            h = [dolfinx.fem.Constant(self.mesh, PETSc.ScalarType(c.coefficient)) for c in s.convection]
            ambient = [dolfinx.fem.Constant(self.mesh, PETSc.ScalarType(c.ambient_temperature)) for c in s.convection]
            bilinear = sum(h[e] * u * v * ds(e + 1) for e in range(len(h)))
            linear = sum(h[e] * ambient[e] * v * ds(e + 1) for e in range(len(h)))
            self.A_fixed.axpy(1.0, self._matrix(bilinear), PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)
            self.F_fixed = dolfinx.fem.petsc.assemble_vector(dolfinx.fem.form(linear))
            self.F_fixed.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)

        self.T.x.array[:] = s.initial_temperature
        self.T.x.array[self.dirichlet_dofs] = s.dirichlet_temperature
        self.time = 0.0
        self.steps = 0
        self.solves = 0
        self.ksp = None
        self._probe_cells = self._locate_probes()

    # ------------------------------------------------------------------------- construction
    def _matrix(self, form) -> PETSc.Mat:
        matrix = dolfinx.fem.petsc.assemble_matrix(dolfinx.fem.form(form))
        matrix.assemble()
        return matrix

    def _node_to_dof_map(self) -> np.ndarray:
        """Mesh-file node (input index) -> P1 dof, through the geometry's input indices; checked
        against the coordinates."""
        geometry = self.mesh.geometry
        original = np.asarray(geometry.input_global_indices, dtype=np.int64)
        dof_of_node = np.full(len(self.msh.points), -1, dtype=np.int64)
        cells = self.mesh.topology.index_map(2).size_local
        for c in range(cells):
            nodes = original[geometry.dofmap.links(c)]
            dof_of_node[nodes] = self.V.dofmap.cell_dofs(c)
        if (dof_of_node < 0).any():
            raise InternalError("node-to-dof map: a mesh node has no P1 dof")
        coordinates = self.V.tabulate_dof_coordinates()[dof_of_node, :2]
        extent = np.ptp(self.msh.points, axis=0).max()
        error = np.abs(coordinates - self.msh.points).max()
        if error > 1e-12 * extent:
            raise InternalError(f"node-to-dof map: dof coordinates differ from the mesh by {error:g} m")
        return dof_of_node

    def _segment_facets(self) -> np.ndarray:
        """Boundary segment -> dolfinx facet (edge) index, via the topology's vertices."""
        topology, geometry = self.mesh.topology, self.mesh.geometry
        topology.create_connectivity(2, 0)
        topology.create_connectivity(1, 0)
        original = np.asarray(geometry.input_global_indices, dtype=np.int64)
        cell_vertices, facet_vertices = topology.connectivity(2, 0), topology.connectivity(1, 0)
        node_of_vertex = np.full(topology.index_map(0).size_local, -1, dtype=np.int64)
        for c in range(topology.index_map(2).size_local):
            node_of_vertex[cell_vertices.links(c)] = original[geometry.dofmap.links(c)]
        facet_of_pair = {}
        for f in range(topology.index_map(1).size_local):
            a, b = node_of_vertex[facet_vertices.links(f)]
            facet_of_pair[(min(a, b), max(a, b))] = f
        nodes = self.boundary.node_index[self.boundary.segments]
        try:
            return np.asarray([facet_of_pair[(min(a, b), max(a, b))] for a, b in nodes], dtype=np.int32)
        except KeyError:
            raise InternalError("a boundary segment is not an edge of the dolfinx mesh") from None

    def _locate_probes(self) -> list[int]:
        if not self.settings.probes:
            return []
        points = np.zeros((len(self.settings.probes), 3))
        points[:, :2] = [p.position for p in self.settings.probes]
        tree = dolfinx.geometry.BoundingBoxTree(self.mesh, 2)
        candidates = dolfinx.geometry.compute_collisions(tree, points)
        colliding = dolfinx.geometry.compute_colliding_cells(self.mesh, candidates, points)
        cells = []
        for i, probe in enumerate(self.settings.probes):
            found = colliding.links(i)
            if len(found) == 0:
                raise InputError(f"fem.probe[{i}] '{probe.name}': the point ({probe.position[0]:g}, "
                                 f"{probe.position[1]:g}) m is outside the tool mesh")
            cells.append(int(found[0]))
        self._probe_points = points
        return cells

    # ------------------------------------------------------------------------------ windows
    def contact_terms(self, window: dict) -> tuple[PETSc.Mat, PETSc.Vec, PETSc.Vec]:
        """H, the contact matrix (contact_matrix_aa/ab/bb into the 2x2 block of each segment), F
        (weighted temperature) and G (friction heat), all as nodal terms on the segment's two nodes."""
        H = self.K.duplicate(copy=False)
        H.zeroEntries()
        aa, ab, bb = window["contact_matrix_aa"], window["contact_matrix_ab"], window["contact_matrix_bb"]
        for s, (a, b) in enumerate(self.segment_dofs):
            H.setValues([a, b], [a, b], [aa[s], ab[s], ab[s], bb[s]], addv=PETSc.InsertMode.ADD_VALUES)
        H.assemble()
        F, G = H.createVecLeft(), H.createVecLeft()
        loads = np.zeros(len(self.lumped.array)), np.zeros(len(self.lumped.array))
        for target, (name_a, name_b) in zip(loads, [("weighted_temperature_a", "weighted_temperature_b"),
                                                     ("friction_heat_a", "friction_heat_b")]):
            np.add.at(target, self.segment_dofs[:, 0], window[name_a])
            np.add.at(target, self.segment_dofs[:, 1], window[name_b])
        F.array[:], G.array[:] = loads
        return H, F, G

    def explicit_bound(self, A: PETSc.Mat) -> float:
        """Forward Euler stability: dt <= 2 / max_i sum_j |A_ij| / m_i over free rows and columns
        (Gershgorin on M_L^-1 A), sufficient."""
        rows, columns, values = A.getValuesCSR()
        m = self.lumped.array
        worst = 0.0
        for i in np.flatnonzero(self.free):
            span = slice(rows[i], rows[i + 1])
            keep = self.free[columns[span]]
            worst = max(worst, np.abs(values[span][keep]).sum() / m[i])
        return 2.0 / worst if worst > 0 else np.inf

    def advance(self, window: dict, steps: int) -> tuple[float, float]:
        """`steps` steps of fem.time_step with this window's contact terms; returns the heat into
        the tool through the contact (conduction + friction) and the friction part [J/m]."""
        s, dt, theta = self.settings, self.settings.time_step, self.settings.theta
        H, F, G = self.contact_terms(window)
        A = self.A_fixed.copy()
        A.axpy(1.0, H, PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)
        b = self.F_fixed.copy()
        b.axpy(1.0, F)
        b.axpy(1.0, G)
        load_total = F.sum() + G.sum()
        ones = H.createVecLeft()
        ones.set(1.0)
        column_sums = H.createVecRight()
        H.multTranspose(ones, column_sums)  # 1^T H: the contact heat is load_total - (1^T H) T

        if theta > 0:
            S = self.M.copy()
            S.scale(1.0 / dt)
            S.axpy(theta, A, PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)
            S.zeroRows(self.dirichlet_dofs, diag=1.0)
            self.ksp = PETSc.KSP().create(MPI.COMM_SELF)
            self.ksp.setOperators(S)
            self.ksp.setType(PETSc.KSP.Type.PREONLY)
            self.ksp.getPC().setType(PETSc.PC.Type.LU)
            self.ksp.setFromOptions()
        else:
            bound = self.explicit_bound(A)
            if dt > bound:
                raise InputError(f"fem.time_step = {dt:g} s is above the forward-Euler stability bound "
                                 f"{bound:.4g} s of this window's contact terms (use a theta scheme)")

        T = self.T.vector
        work, rhs, solution = A.createVecLeft(), A.createVecLeft(), A.createVecLeft()
        heat = friction = 0.0
        flux_before = load_total - column_sums.dot(T)
        for _ in range(steps):
            A.mult(T, work)  # A T
            if theta > 0:
                self.M.mult(T, rhs)
                rhs.scale(1.0 / dt)
                rhs.axpy(-(1.0 - theta), work)
                rhs.axpy(1.0, b)
                rhs.array[self.dirichlet_dofs] = s.dirichlet_temperature
                self.ksp.solve(rhs, solution)
                self.solves += 1
                self.linear_iterations = getattr(self, "linear_iterations", 0) + self.ksp.getIterationNumber()
                T.array[:] = solution.array
            else:
                T.array[:] += dt * (b.array - work.array) / self.lumped.array
                T.array[self.dirichlet_dofs] = s.dirichlet_temperature
            if not np.isfinite(T.array).all():
                bad = int(np.argmax(~np.isfinite(T.array)))
                node = int(np.flatnonzero(self.dof_of_node == bad)[0])
                raise NumericalError(f"temperature at step {self.steps + 1} (t = {self.time + dt:g} s) is "
                                     f"{T.array[bad]} at mesh node {self.msh.node_tags[node]}")
            flux_after = load_total - column_sums.dot(T)
            heat += dt * ((1.0 - theta) * flux_before + theta * flux_after)
            friction += dt * G.sum()
            flux_before = flux_after
            self.steps += 1
            self.time += dt
        self.T.x.scatter_forward()
        return heat, friction

    # ------------------------------------------------------------------------------ results
    def boundary_temperature(self) -> np.ndarray:
        return self.T.x.array[self.boundary_dofs].copy()

    def internal_energy(self) -> float:
        """int rho cp T over the tool [J/m] (T_ref = 0 K), by a dolfinx form."""
        return float(dolfinx.fem.assemble_scalar(self.energy_form))

    def probe_temperatures(self) -> list[float]:
        if not self._probe_cells:
            return []
        values = self.T.eval(self._probe_points, np.asarray(self._probe_cells, dtype=np.int32))
        return [float(v) for v in np.asarray(values).ravel()]

    def peak_temperature(self) -> float:
        return float(self.T.x.array.max())
