"""The kernel's inputs in a few typed bundles (numba-compatible named tuples of arrays).

Each field is a NumPy array; the packing of each is documented in :mod:`raildrive.simulation.layout` (plant,
solver, status), :mod:`raildrive.control.layout` (control) and where the arrays are built
(:mod:`raildrive.simulation.assembly`). A named tuple counts as one argument of a compiled function, and its
fields are read by name inside it, so no function of the kernel takes more than a handful of arguments.
"""

from __future__ import annotations

from collections import namedtuple

#: The plant: packed parameters of every drive, the global spring and wheel tables, the vehicle.
#: ``pg`` (N_PG), ``ig`` (N_IG, int), ``pd`` (D, N_PD), ``idr`` (D, N_ID, int), ``pm`` (D, N_MOTOR),
#: ``Jinv`` (M) inverse inertias, springs ``sp_a``, ``sp_b`` (S, int: global masses), ``sp_ba``, ``sp_bb``
#: (twist coefficients), ``sp_k``, ``sp_c`` (stiffness, damping on the spring's own side), wheels ``wf``
#: (W, N_WF), ``iwh`` (W, N_IW, int), ``pv`` (V, N_VEHICLE) the vehicle masses; the layout's state indices
#: ``ang_of``, ``spd_of`` (M), ``veh_v``, ``veh_x`` (V) and ``held`` (rows of z held at constant speed);
#: ``body`` (:data:`Body`) the locomotive body (empty arrays without one).
Plant = namedtuple("Plant", ["pg", "ig", "pd", "idr", "pm", "Jinv", "sp_a", "sp_b", "sp_ba", "sp_bb", "sp_k",
                             "sp_c", "wf", "iwh", "pv", "ang_of", "spd_of", "veh_v", "veh_x", "held", "body",
                             "route"])

#: A route (:mod:`raildrive.track.tables`, :mod:`raildrive.models.curving`) as the kernel reads it: ``geometry``
#: (n, 4), friction per rail ``fr_s`` (2, m), ``fr_c`` (2, m, 5), ``fr_n`` (2, int), irregularity ``irr_head`` (3),
#: ``irr`` (k, 2), the attitude table ``att_head`` (9), ``att`` (4, n_kappa, n_aq, n_f, 4), ``pr`` (N_PR) floats,
#: per axle ``d_ax`` (D) its distance behind the leading axle (m) and ``q0`` (D) its static wheel load (N), per
#: wheel ``rail`` (W, int: 0 right, 1 left) and ``ct`` (W, 5) the combined-creep contact. Empty without a route.
Route = namedtuple("Route", ["geometry", "fr_s", "fr_c", "fr_n", "irr_head", "irr", "att_head", "att", "pr", "d_ax",
                             "q0", "rail", "ct"])

#: The locomotive body (:mod:`raildrive.models.body`) as the kernel reads it: state indices of each DOF's position
#: and velocity ``qpos``, ``qvel`` (n_q, int), ``minv`` (n_q) inverse masses, ``is_x`` (n_q, int) 1 for a DOF along
#: the track; the element table ``e_dof`` (n_e, 4, int), ``e_b`` (n_e, 4), ``e_k``, ``e_c``, ``e_pre``, ``e_off``
#: (n_e); the input map by column ``in_n`` (N_INPUTS, int), ``in_row`` (N_INPUTS, n_q, int: DOFs), ``in_val``
#: (N_INPUTS, n_q); the outputs ``out_c0`` (n_y) constant part, ``out_n`` (n_y, int), ``out_idx`` (n_y, 2 n_q, int:
#: state indices), ``out_val`` (n_y, 2 n_q), ``out_u`` (n_y, N_INPUTS); ``q_ref`` (n_q) the static state; ``rec``
#: (int) the recorder's table (``REC_*`` of :mod:`raildrive.simulation.layout`).
Body = namedtuple("Body", ["qpos", "qvel", "minv", "is_x", "e_dof", "e_b", "e_k", "e_c", "e_pre", "e_off", "in_n",
                           "in_row", "in_val", "out_c0", "out_n", "out_idx", "out_val", "out_u", "q_ref", "rec"])

#: The control: ``pc`` (D, N_PC) parameters and ``cs`` (D, N_CS) state of each drive's controller, ``cg``
#: (N_CG) the state shared by the drives (the reference speed across the axles); the electrical excitations'
#: parameters ``xp`` (D, N_XP) and state ``xs`` (D, N_XS) (:mod:`raildrive.models.excitations`; zeros: all off).
Control = namedtuple("Control", ["pc", "cs", "cg", "xp", "xs"])

#: Scenario events as tables: per drive the torque request ``tq_t``, ``tq_v`` (D, n) with ``tq_n`` (D, int)
#: entries in use; per wheel the Polach parameters ``fr_t`` (W, n), ``fr_c`` (W, n, 5), ``fr_n`` (W, int).
Events = namedtuple("Events", ["tq_t", "tq_v", "tq_n", "fr_t", "fr_c", "fr_n"])

#: Solver settings: ``sv`` (N_SV) floats, ``si`` (N_SI) integers.
Solver = namedtuple("Solver", ["sv", "si"])

#: Output: the row-major chunk buffers ``out`` (rows, n_columns) and ``fast`` (rows, n_fast_columns), per
#: drive ``last`` (D, 4) the previous recorded row's ``[t, int u_alpha, int u_beta, E_dc]`` for interval means,
#: and the recorded column of each global mass ``mass_col`` (M, int) and spring ``spring_col`` (S, int).
Buffers = namedtuple("Buffers", ["out", "fast", "last", "mass_col", "spring_col"])

#: Work space and the inverters' state, carried between calls: ``cond`` (W, 5) Polach parameters in force,
#: ``torque`` (M) torque accumulator, ``K`` (5, N) stage slopes, ``ytmp``, ``y_prev``, ``y_int`` (N), per drive
#: ``legs`` (D, 3) leg voltages in force, ``m_cur``, ``m_next`` (D, 3) leg references in force and computed,
#: ``t_sw`` (D, 3) pending switching instants (absolute, s; inf once done), ``s_start`` (D, 3), ``i_abc`` (D, 3),
#: ``t_sample`` (D) time of the drive's next control sample (s), ``k_next`` (D, int) its index, ``t_hp`` (D)
#: the start of the drive's present half period (the controller's time of its last sample), ``wz`` (8, m)
#: exponential-step work space, ``zc`` (D, N_ZC, complex) its per-drive rotor-flux terms, ``vw`` (D) wheelset
#: circumferential speeds for the reference speed, ``fveh`` the creep-force accumulator of each vehicle mass (V) or
#: each axle (D, body), ``qw`` (W) each wheel's load in force (N), ``me``, ``tmesh`` (D) each drive's motor torque
#: and mesh torque of the evaluation, ``bu`` (N_INPUTS) the body's inputs and ``bacc`` (n_q) its force accumulator.
#: On a route: ``wk`` (W, N_WK) each wheel's curving inputs, ``ak`` (D, N_AK) each axle's route state, ``rs``
#: (N_RS) the vehicle's, ``wi`` (2, 4) and ``att_out`` (4) work space of the lookups. Pulse patterns: ``t_sw2``
#: (D, 3) each leg's second pending edge (inf: none), ``m3`` (3) work space; ``udc`` (D) each drive's DC-link
#: voltage in force (V) when it has a DC-link model (:mod:`raildrive.models.dclink`).
Work = namedtuple("Work", ["cond", "torque", "K", "ytmp", "y_prev", "y_int", "legs", "m_cur", "m_next", "t_sw",
                           "s_start", "i_abc", "t_sample", "k_next", "t_hp", "wz", "zc", "vw", "fveh", "qw", "me",
                           "tmesh", "bu", "bacc", "wk", "ak", "rs", "wi", "att_out", "t_sw2", "m3", "udc"])

#: The exponential integrator's operators (:class:`raildrive.simulation.exponential.Operators`): ``L`` (m, m)
#: block-diagonal, ``sparse`` (p, m + 2, int), per block ``ops`` (nb, 2, m_b, m_b) and ``weights`` (nb, 5, p_b,
#: m_b) (padded to the largest block), ``blk`` (nb, 4, int) each block's start and size in z and first row and
#: number of rows of N, per wheel ``c_lin`` (W) the creep dampers in ``L`` and ``c_req`` (W) those asked for,
#: ``of`` (N_OF) floats, ``oi`` (N_OI, int).
Operators = namedtuple("Operators", ["L", "sparse", "ops", "weights", "blk", "c_lin", "c_req", "of", "oi"])

#: The kernel's status between calls: ``st`` (N_ST, int), ``sf`` (N_SF).
Status = namedtuple("Status", ["st", "sf"])
