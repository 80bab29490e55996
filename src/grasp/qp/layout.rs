//! The fixed sparsity structure of Problem (3.1)/(3.5) in clarabel's standard form
//! `min 1/2 x'Px  s.t.  Ax + s = b,  s in K`, and the positions of the entries of `A` that depend
//! on the NLP parameters `theta` and `t`, so that a re-solve only overwrites values.
//!
//! Variable order (columns): `x = [r0, r1, r2, q0, q1, c_0n, c_0t, c_1n, c_1t, ...]`.
//!
//! Row order: the zero cone first, then the non-negative cone:
//! - rows `0..3`: equilibrium (3.1b) `G c = -w`;
//! - rows `3..3+N`: compliance (3.1c) `c_in + n_i.[r0, r1] + (p_i x n_i) r2 - s_j (n_i.a) q_j = 0`;
//! - row `3+N` (fixed preload only): preload (3.1e) `sum_{i in M_0} (n_i.a) c_in + (t_i.a) c_it = F`;
//! - `mu = 0` only: `N` rows `c_it = 0` (the friction cone (3.1f) degenerates to a line);
//! - non-negative cone, `mu > 0`: per contact `c_it - mu c_in <= 0`, `-c_it - mu c_in <= 0` (3.1f);
//! - non-negative cone, `mu = 0`: per contact `-c_in <= 0` (3.1d).

use super::ContactGeometry;

/// Column of `r0`; `r1`, `r2`, `q0`, `q1` follow.
pub(super) const COL_R0: usize = 0;
/// Column of `q0`.
pub(super) const COL_Q0: usize = 3;
/// Number of displacement variables `[r, q]`.
pub(super) const N_DISPLACEMENTS: usize = 5;

/// Column of `c_in`.
pub(super) fn col_cn(i: usize) -> usize {
    N_DISPLACEMENTS + 2 * i
}

/// Column of `c_it`.
pub(super) fn col_ct(i: usize) -> usize {
    N_DISPLACEMENTS + 2 * i + 1
}

/// The sparsity of `A` with the value of every entry at one parameter point, and the indices
/// (into `values`) of the parameter-dependent entries.
#[derive(Debug, Clone)]
pub(super) struct Layout {
    /// Number of contacts `N`.
    pub n_contacts: usize,
    /// Rows in the zero cone.
    pub m_eq: usize,
    /// Rows in the non-negative cone.
    pub m_in: usize,
    /// Row of the preload constraint (3.1e), `None` for Problem (3.5).
    pub preload_row: Option<usize>,
    /// CSC column pointers of `A`.
    pub colptr: Vec<usize>,
    /// CSC row indices of `A`.
    pub rowval: Vec<usize>,
    /// CSC values of `A` (unscaled), rewritten by [`Layout::write_parameters`].
    pub values: Vec<f64>,
    /// Per contact: index of `p_i x n_i` in column `r2`, compliance row.
    pub idx_r2: Vec<usize>,
    /// Per contact: index of `-s_j (n_i.a)` in column `q_j`, compliance row.
    pub idx_q: Vec<usize>,
    /// Per contact: index of `p_i x n_i` in column `c_in`, torque row of (3.1b).
    pub idx_cn_torque: Vec<usize>,
    /// Per contact: index of `p_i x t_i` in column `c_it`, torque row of (3.1b).
    pub idx_ct_torque: Vec<usize>,
    /// Per contact on jaw 0 (fixed preload): index of `n_i.a` in column `c_in`, preload row.
    pub idx_cn_preload: Vec<Option<usize>>,
    /// Per contact on jaw 0 (fixed preload): index of `t_i.a` in column `c_it`, preload row.
    pub idx_ct_preload: Vec<Option<usize>>,
}

/// Appends entries of one column, keeping rows increasing.
struct ColumnBuilder {
    colptr: Vec<usize>,
    rowval: Vec<usize>,
    values: Vec<f64>,
}

impl ColumnBuilder {
    fn push(&mut self, row: usize, value: f64) -> usize {
        self.rowval.push(row);
        self.values.push(value);
        self.rowval.len() - 1
    }

    fn end_column(&mut self) {
        self.colptr.push(self.rowval.len());
    }
}

impl Layout {
    /// Builds the structure for `contacts`; parameter-dependent entries are stored explicitly
    /// (also when zero at this point) so that their positions never change.
    pub fn new(contacts: &[ContactGeometry], friction: f64, fixed_preload: bool) -> Self {
        let n = contacts.len();
        let preload_row = fixed_preload.then_some(3 + n);
        let stick_rows = if friction == 0.0 { n } else { 0 };
        let m_eq = 3 + n + usize::from(fixed_preload) + stick_rows;
        let m_in = if friction == 0.0 { n } else { 2 * n };
        let compliance_row = |i: usize| 3 + i;
        let stick_row = |i: usize| 3 + n + usize::from(fixed_preload) + i;

        let mut b = ColumnBuilder {
            colptr: vec![0],
            rowval: Vec::new(),
            values: Vec::new(),
        };
        let mut idx_r2 = vec![0; n];
        let mut idx_q = vec![0; n];
        let mut idx_cn_torque = vec![0; n];
        let mut idx_ct_torque = vec![0; n];
        let mut idx_cn_preload = vec![None; n];
        let mut idx_ct_preload = vec![None; n];

        // Columns r0, r1: n_i . [r0, r1] in the compliance rows (constant).
        for axis in 0..2 {
            for (i, c) in contacts.iter().enumerate() {
                b.push(compliance_row(i), c.normal[axis]);
            }
            b.end_column();
        }
        // Column r2: p_i x n_i in the compliance rows (depends on t_i).
        for (i, idx) in idx_r2.iter_mut().enumerate() {
            *idx = b.push(compliance_row(i), 0.0);
        }
        b.end_column();
        // Columns q0, q1: -s_j (n_i . a) for the contacts on jaw j (depends on theta).
        for jaw in 0..2 {
            for (i, c) in contacts.iter().enumerate() {
                if c.jaw == jaw {
                    idx_q[i] = b.push(compliance_row(i), 0.0);
                }
            }
            b.end_column();
        }
        // Contact force columns.
        for (i, c) in contacts.iter().enumerate() {
            // c_in
            b.push(0, c.normal.x);
            b.push(1, c.normal.y);
            idx_cn_torque[i] = b.push(2, 0.0);
            b.push(compliance_row(i), 1.0);
            if let (Some(row), 0) = (preload_row, c.jaw) {
                idx_cn_preload[i] = Some(b.push(row, 0.0));
            }
            if friction == 0.0 {
                b.push(m_eq + i, -1.0);
            } else {
                b.push(m_eq + 2 * i, -friction);
                b.push(m_eq + 2 * i + 1, -friction);
            }
            b.end_column();
            // c_it
            b.push(0, c.tangent.x);
            b.push(1, c.tangent.y);
            idx_ct_torque[i] = b.push(2, 0.0);
            if let (Some(row), 0) = (preload_row, c.jaw) {
                idx_ct_preload[i] = Some(b.push(row, 0.0));
            }
            if friction == 0.0 {
                b.push(stick_row(i), 1.0);
            } else {
                b.push(m_eq + 2 * i, 1.0);
                b.push(m_eq + 2 * i + 1, -1.0);
            }
            b.end_column();
        }

        Self {
            n_contacts: n,
            m_eq,
            m_in,
            preload_row,
            colptr: b.colptr,
            rowval: b.rowval,
            values: b.values,
            idx_r2,
            idx_q,
            idx_cn_torque,
            idx_ct_torque,
            idx_cn_preload,
            idx_ct_preload,
        }
    }

    /// Number of variables `5 + 2N`.
    pub(crate) fn n_variables(&self) -> usize {
        N_DISPLACEMENTS + 2 * self.n_contacts
    }

    /// Number of constraint rows.
    pub(crate) fn n_rows(&self) -> usize {
        self.m_eq + self.m_in
    }

    /// Writes the parameter-dependent entries for the effector x axis `a = [cos theta,
    /// sin theta]` (object frame) and the contact points `p` (object frame).
    pub fn write_parameters(&mut self, contacts: &[ContactGeometry], a: [f64; 2], p: &[[f64; 2]]) {
        for (i, c) in contacts.iter().enumerate() {
            let p_cross_n = p[i][0] * c.normal.y - p[i][1] * c.normal.x;
            let p_cross_t = p[i][0] * c.tangent.y - p[i][1] * c.tangent.x;
            let n_dot_a = c.normal.x * a[0] + c.normal.y * a[1];
            let t_dot_a = c.tangent.x * a[0] + c.tangent.y * a[1];
            self.values[self.idx_r2[i]] = p_cross_n;
            self.values[self.idx_q[i]] = -c.closing_sign * n_dot_a;
            self.values[self.idx_cn_torque[i]] = p_cross_n;
            self.values[self.idx_ct_torque[i]] = p_cross_t;
            if let Some(k) = self.idx_cn_preload[i] {
                self.values[k] = n_dot_a;
            }
            if let Some(k) = self.idx_ct_preload[i] {
                self.values[k] = t_dot_a;
            }
        }
    }

    /// Writes into `out` (the shape of `values`) the derivative of `A`'s values with respect to
    /// parameter `j` at the effector x axis `a`: `j = 0` is `theta` (`da/dtheta = a_perp`),
    /// `j = 1 + i` is `t_i` (`dp_i/dt_i = e_i`, the edge vector); every other entry is
    /// constant and gets 0. Each entry of [`Layout::write_parameters`] is linear in `a` or in
    /// `p_i`, so these are its exact derivatives (`envelope`'s list).
    pub fn parameter_derivative(
        &self,
        contacts: &[ContactGeometry],
        a: [f64; 2],
        j: usize,
        out: &mut [f64],
    ) {
        out.fill(0.0);
        let cross = |u: [f64; 2], v: [f64; 2]| u[0] * v[1] - u[1] * v[0];
        let dot = |u: [f64; 2], v: [f64; 2]| u[0] * v[0] + u[1] * v[1];
        if j == 0 {
            let a_perp = [-a[1], a[0]];
            for (i, c) in contacts.iter().enumerate() {
                let n = [c.normal.x, c.normal.y];
                let t = [c.tangent.x, c.tangent.y];
                out[self.idx_q[i]] = -c.closing_sign * dot(n, a_perp);
                if let Some(k) = self.idx_cn_preload[i] {
                    out[k] = dot(n, a_perp);
                }
                if let Some(k) = self.idx_ct_preload[i] {
                    out[k] = dot(t, a_perp);
                }
            }
        } else {
            let i = j - 1;
            let c = &contacts[i];
            let e = [c.edge.x, c.edge.y];
            let e_cross_n = cross(e, [c.normal.x, c.normal.y]);
            out[self.idx_r2[i]] = e_cross_n;
            out[self.idx_cn_torque[i]] = e_cross_n;
            out[self.idx_ct_torque[i]] = cross(e, [c.tangent.x, c.tangent.y]);
        }
    }
}
