//! After a solve: the nodal velocity and pressure (mean-free), the rigid
//! velocities, the loads on the object from the weak-form residual, and the
//! fields at the quadrature points for the D equation.

use super::*;

impl StokesSolver {
    pub(super) fn postprocess(&mut self) {
        let n_ang = self.mesh.n_ang();
        let n_rad = self.mesh.n_rad();
        self.rigid_vel = std::array::from_fn(|r| self.sol[self.rigid_offset + r]);
        let [ux, uy, om] = self.rigid_vel;
        for a in 0..n_ang {
            for r in 0..n_rad {
                let g = a * n_rad + r;
                let (vx, vy) = if r == 0 {
                    let dx = self.node_x[g] - self.x_o[0];
                    let dy = self.node_y[g] - self.x_o[1];
                    (ux - om * dy, uy + om * dx)
                } else if r == n_rad - 1 {
                    (self.wall_values[2 * a], self.wall_values[2 * a + 1])
                } else {
                    let i = 2 * (a * (n_rad - 2) + r - 1);
                    (self.sol[i], self.sol[i + 1])
                };
                self.u_nodes[2 * g] = vx;
                self.u_nodes[2 * g + 1] = vy;
            }
        }
        self.p_nodes[0] = 0.0;
        for gp in 1..self.p_nodes.len() {
            self.p_nodes[gp] = self.sol[self.p_offset + gp - 1];
        }
        // Loads from the weak-form residual, with the solver's pressure.
        self.loads = self.compute_loads();
        // Shift pressure to zero mean over the object surface (circle:
        // ds = a dphi, so the mean is the angular average).
        // (Elements of an aligned layout differ in angle: each weighs
        // d phi / d eta, and the mean is over 2 pi.)
        let k = self.k;
        let nq = self.nq;
        let uniform = self.mesh.layout == RayLayout::Uniform;
        let mut acc = 0.0;
        for et in 0..self.mesh.n_theta {
            let width = if uniform {
                1.0
            } else {
                self.mesh.angle_at(self.x_o, et, 0.0).1
            };
            for q in 0..nq {
                let mut p = 0.0;
                for j in 0..k {
                    let ap = (et * (k - 1) + j) % self.n_pang;
                    p += self.p1_at_q[q * k + j] * self.p_nodes[ap * self.n_prad];
                }
                acc += width * self.qw[q] * p;
            }
        }
        let mean = if uniform {
            acc / (2.0 * self.mesh.n_theta as f64)
        } else {
            acc / (2.0 * PI)
        };
        for p in self.p_nodes.iter_mut() {
            *p -= mean;
        }
    }

    pub(super) fn gather_element(&self, e: usize, ue: &mut [f64], pe: &mut [f64]) {
        let k = self.k;
        let n_r = self.mesh.n_r;
        let (et, er) = (e / n_r, e % n_r);
        for j in 0..=k {
            for i in 0..=k {
                let g = self.mesh.global_node(e, i, j);
                let l = j * (k + 1) + i;
                ue[2 * l] = self.u_nodes[2 * g];
                ue[2 * l + 1] = self.u_nodes[2 * g + 1];
            }
        }
        for j in 0..k {
            for i in 0..k {
                let ap = (et * (k - 1) + j) % self.n_pang;
                let rp = er * (k - 1) + i;
                pe[j * k + i] = self.p_nodes[ap * self.n_prad + rp];
            }
        }
    }

    pub(super) fn compute_loads(&self) -> ObjectLoads {
        // Forcing is needed for the active part: it was used at assembly and
        // is recomputed here from the element right-hand sides: the active
        // part of the rigid-mode residual is (beta S:E part) + (rhs part).
        // Only the object's ring of elements contributes, and in each only
        // the k + 1 object nodes (local i = 0, l = j (k + 1)) carry the
        // rigid modes: so per point the velocity gradient and pressure,
        // the stress, and sums over those k + 1 nodes alone (the rows of
        // K_e u_e the rigid modes test, their gradients).
        let k = self.k;
        let k1 = k + 1;
        let nbv = k1 * k1;
        let nbp = k * k;
        let nq2 = self.nq * self.nq;
        let nfull = self.nfull;
        let dl = data_len(k, self.nq);
        let mut loads = ObjectLoads::default();
        let mut ue = [0.0; 2 * MAX_NB];
        let mut pe = [0.0; MAX_NB];
        for et in 0..self.mesh.n_theta {
            let e = et * self.mesh.n_r;
            self.gather_element(e, &mut ue, &mut pe);
            let lever = &self.rigid_lever[et * k1..(et + 1) * k1];
            let data = &self.edata[e * dl..(e + 1) * dl];
            let f = &data[dl - nfull..];
            let dq = &data[..6 * nq2];
            let geom = &self.geom[e * nq2 * GEOM_STRIDE..(e + 1) * nq2 * GEOM_STRIDE];
            let mut visc = [0.0; 3];
            let mut pres = [0.0; 3];
            // (K_e u_e) at the object nodes' velocity rows, [j][c]
            let mut ku = [[0.0; 2]; MAX_ORDER + 1];
            for q in 0..nq2 {
                let g = &geom[q * GEOM_STRIDE..(q + 1) * GEOM_STRIDE];
                let (g2, g3, g4, g5, w) = (g[2], g[3], g[4], g[5], g[6]);
                let dxi = &self.tab_v.dxi[q * nbv..(q + 1) * nbv];
                let deta = &self.tab_v.deta[q * nbv..(q + 1) * nbv];
                let mut r = [0.0; 4];
                for ((u, &a), &b) in ue[..2 * nbv].chunks_exact(2).zip(dxi).zip(deta) {
                    r[0] += a * u[0];
                    r[1] += b * u[0];
                    r[2] += a * u[1];
                    r[3] += b * u[1];
                }
                let p: f64 = self.tab_p.val[q * nbp..(q + 1) * nbp]
                    .iter()
                    .zip(&pe[..nbp])
                    .map(|(a, b)| a * b)
                    .sum();
                let (t, _) = matfree::point_stress(g, &dq[6 * q..6 * q + 6], r, p);
                let gu = [
                    [g2 * r[0] + g4 * r[1], g3 * r[0] + g5 * r[1]],
                    [g2 * r[2] + g4 * r[3], g3 * r[2] + g5 * r[3]],
                ];
                let mut gv = [[[0.0; 2]; 2]; 3]; // grad of the rigid modes
                for (j, kj) in ku[..k1].iter_mut().enumerate() {
                    let l = j * k1;
                    let (a, b) = (dxi[l], deta[l]);
                    kj[0] += a * t[0] + b * t[1];
                    kj[1] += a * t[2] + b * t[3];
                    let gx = g2 * a + g4 * b;
                    let gy = g3 * a + g5 * b;
                    // translation modes
                    gv[0][0][0] += gx;
                    gv[0][0][1] += gy;
                    gv[1][1][0] += gx;
                    gv[1][1][1] += gy;
                    // rotation mode: values lever[j]
                    for c in 0..2 {
                        gv[2][c][0] += lever[j][c] * gx;
                        gv[2][c][1] += lever[j][c] * gy;
                    }
                }
                let eu = sym(gu);
                for r in 0..3 {
                    let ev = sym(gv[r]);
                    let ee = eu[0][0] * ev[0][0] + eu[1][1] * ev[1][1] + 2.0 * eu[0][1] * ev[0][1];
                    visc[r] -= w * 2.0 * ee;
                    pres[r] += w * p * (gv[r][0][0] + gv[r][1][1]);
                }
            }
            // Total rigid-mode residual from the element operator and rhs:
            // R = K u_e - f (velocity rows), tested with the rigid modes.
            // Active part = -(R + visc_residual + pres_residual) split:
            // R = -(visc + pres + active)  =>  active = -R - visc - pres.
            let mut res = [0.0; 3];
            for (j, kj) in ku[..k1].iter().enumerate() {
                let lo = j * k1;
                for c in 0..2 {
                    let rr = kj[c] - f[2 * lo + c];
                    let t = [
                        if c == 0 { 1.0 } else { 0.0 },
                        if c == 1 { 1.0 } else { 0.0 },
                        lever[j][c],
                    ];
                    for r in 0..3 {
                        res[r] += t[r] * rr;
                    }
                }
            }
            for r in 0..3 {
                loads.viscous[r] += visc[r];
                loads.pressure[r] += pres[r];
                loads.active[r] += -res[r] - visc[r] - pres[r];
            }
        }
        loads
    }

    /// Nodal velocities of the last solve, `[ux, uy]` per velocity node.
    pub fn velocity(&self) -> &[f64] {
        &self.u_nodes
    }

    /// Pressure at the pressure nodes (mean zero over the object surface).
    pub fn pressure(&self) -> &[f64] {
        &self.p_nodes
    }

    /// Pressure interpolated to the velocity nodes (computed on each call:
    /// only recorded frames need it, so the time step does not pay for it).
    pub fn pressure_at_velocity_nodes(&self) -> Vec<f64> {
        let k = self.k;
        let n_r = self.mesh.n_r;
        let mut p_at_v = vec![0.0; self.node_x.len()];
        for e in 0..self.mesh.n_elements() {
            let (et, er) = (e / n_r, e % n_r);
            for jv in 0..=k {
                for iv in 0..=k {
                    let mut p = 0.0;
                    for jp in 0..k {
                        for ip in 0..k {
                            let ap = (et * (k - 1) + jp) % self.n_pang;
                            let rp = er * (k - 1) + ip;
                            p += self.p_to_v[jv * k + jp]
                                * self.p_to_v[iv * k + ip]
                                * self.p_nodes[ap * self.n_prad + rp];
                        }
                    }
                    p_at_v[self.mesh.global_node(e, iv, jv)] = p;
                }
            }
        }
        p_at_v
    }

    /// The hydrodynamic traction `(-p I + 2E) . n` the fluid exerts on the
    /// object at its surface nodes (`Mesh::object_loop` order), `[t_x, t_y]`
    /// per node, `n` the unit normal out of the object into the fluid: the
    /// element polynomials of `u` and `p` and their gradient evaluated at
    /// each node, averaged over the two elements that share an element
    /// corner. With the active traction `sigma_a . n` it adds up to the
    /// force on the object (test `surface_tractions_add_up_to_the_loads`);
    /// the paper draws it against `alpha (D - I/2) . n` (its Fig. 4).
    /// Computed on each call: only recorded frames need it.
    pub fn surface_tractions(&self) -> Vec<f64> {
        let k = self.k;
        let k1 = k + 1;
        let n_ang = self.mesh.n_ang();
        let basis = Lagrange1d::gll(k);
        // Derivatives of the radial basis at xi = -1 and of the angular
        // basis at each GLL node, `[node * k1 + basis]`.
        let mut val = vec![0.0; k1];
        let mut der = vec![0.0; k1 * k1];
        for (j, &x) in basis.nodes.iter().enumerate() {
            basis.eval(x, &mut val, &mut der[j * k1..(j + 1) * k1]);
        }
        let mut out = vec![0.0; 2 * n_ang];
        let mut count = vec![0u8; n_ang];
        let mut ue = [0.0; 2 * MAX_NB];
        let mut pe = [0.0; MAX_NB];
        for et in 0..self.mesh.n_theta {
            let e = et * self.mesh.n_r;
            self.gather_element(e, &mut ue, &mut pe);
            for j in 0..k1 {
                let eta = basis.nodes[j];
                let m = self.mesh.map(self.x_o, e, -1.0, eta);
                // d u_c / d xi and d u_c / d eta at local node (0, j)
                let (mut dxi, mut deta) = ([0.0; 2], [0.0; 2]);
                for i in 0..k1 {
                    let l = j * k1 + i;
                    let w = der[i]; // radial basis i at xi = -1 (node 0)
                    dxi[0] += w * ue[2 * l];
                    dxi[1] += w * ue[2 * l + 1];
                }
                for jj in 0..k1 {
                    let l = jj * k1;
                    let w = der[j * k1 + jj];
                    deta[0] += w * ue[2 * l];
                    deta[1] += w * ue[2 * l + 1];
                }
                let [[a, b], [c, d]] = m.jac;
                let det = a * d - b * c;
                // inverse Jacobian: d(xi, eta)/d(x, y)
                let (xi_x, xi_y, eta_x, eta_y) = (d / det, -b / det, -c / det, a / det);
                let g = [
                    [
                        dxi[0] * xi_x + deta[0] * eta_x,
                        dxi[0] * xi_y + deta[0] * eta_y,
                    ],
                    [
                        dxi[1] * xi_x + deta[1] * eta_x,
                        dxi[1] * xi_y + deta[1] * eta_y,
                    ],
                ];
                // pressure at the node: the pressure basis along the
                // surface edge, interpolated to velocity node j
                let mut p = 0.0;
                for jp in 0..k {
                    p += self.p_to_v[j * k + jp] * pe[jp * k];
                }
                let dx = m.x[0] - self.x_o[0];
                let dy = m.x[1] - self.x_o[1];
                let r = dx.hypot(dy);
                let n = [dx / r, dy / r];
                let e12 = g[0][1] + g[1][0];
                let t = [
                    (-p + 2.0 * g[0][0]) * n[0] + e12 * n[1],
                    e12 * n[0] + (-p + 2.0 * g[1][1]) * n[1],
                ];
                let node = (et * k + j) % n_ang;
                out[2 * node] += t[0];
                out[2 * node + 1] += t[1];
                count[node] += 1;
            }
        }
        for (t, &c) in out.chunks_exact_mut(2).zip(&count) {
            t[0] /= c as f64;
            t[1] /= c as f64;
        }
        out
    }

    /// Rigid velocities `(U_x, U_y, Omega)` of the last solve.
    pub fn rigid_velocity(&self) -> [f64; 3] {
        self.rigid_vel
    }

    /// Loads on the object from the weak-form residual of the rigid modes
    /// (using the solver's pinned pressure, for which the parts of a free
    /// DOF sum to zero to round-off after a direct solve, and to the
    /// tolerance after a GMRES one: 1e-8 of the active scale with
    /// [`Reuse::default`]). For a prescribed DOF the force needed to hold it
    /// is minus the total.
    pub fn loads(&self) -> ObjectLoads {
        self.loads
    }

    /// Current node positions.
    pub fn node_positions(&self) -> (&[f64], &[f64]) {
        (&self.node_x, &self.node_y)
    }

    /// Velocity, pressure and velocity gradient of the last solve at the
    /// quadrature points: `u` (2 per point), `p` (1), `grad` (4: `G11, G12,
    /// G21, G22`, `G_ij = du_i/dx_j`). Any output may be omitted.
    pub fn fields_at_quadrature(
        &mut self,
        u: Option<&mut [f64]>,
        p: Option<&mut [f64]>,
        grad: Option<&mut [f64]>,
    ) {
        let mut ue = [0.0; 2 * MAX_NB];
        let mut pe = [0.0; MAX_NB];
        for e in 0..self.mesh.n_elements() {
            self.gather_element(e, &mut ue, &mut pe);
            self.batch.set_element(e, &ue, &pe);
        }
        self.batch.fields(&self.geom, u, p, grad);
    }
}
