//! Setting the solver up for a mesh: the numbering of the velocity,
//! rigid and pressure unknowns (the O-grid's nodes of
//! `activenem_ground::ogrid`, the object ring's velocity DOFs replaced by
//! the three rigid ones), the sparsity pattern with the position of every
//! element entry in it, and the workspaces every later solve reuses.

use super::*;

impl StokesSolver {
    /// Set up the solver for `mesh` with `nq` Gauss points per direction
    /// (`None`: `k + 3`), placed at object centre `x_o`. All rigid DOFs start
    /// free and the wall at rest.
    pub fn new(mesh: Mesh, nq: Option<usize>, x_o: Vec2) -> Result<Self> {
        let k = mesh.k;
        if !(2..=MAX_ORDER).contains(&k) {
            return Err(StokesError::Invalid(format!(
                "order k = {k} (need 2..={MAX_ORDER})"
            )));
        }
        let nq = nq.unwrap_or(k + 3);
        if nq < k + 1 {
            return Err(StokesError::Invalid(format!("nq = {nq} < k + 1")));
        }
        mesh.check_fit(x_o)?;
        let (qx, qw) = gauss_legendre(nq);
        let bv = Lagrange1d::gll(k);
        let bp = Lagrange1d::gll(k - 1);
        let tab_v = Tabulation::new(&bv, &qx);
        let tab_p = Tabulation::new(&bp, &qx);
        let batch = BatchWork::new(&tab_v, &tab_p, mesh.n_elements());
        let mut p_to_v = vec![0.0; (k + 1) * k];
        let mut scratch = vec![0.0; k];
        for (iv, &xv) in bv.nodes.iter().enumerate() {
            bp.eval(xv, &mut p_to_v[iv * k..(iv + 1) * k], &mut scratch);
        }
        let mut p1_at_q = vec![0.0; nq * k];
        for (q, &x) in qx.iter().enumerate() {
            bp.eval(x, &mut p1_at_q[q * k..(q + 1) * k], &mut scratch);
        }

        let n_el = mesh.n_elements();
        let (n_theta, n_r) = (mesh.n_theta, mesh.n_r);
        let n_ang = mesh.n_ang();
        let n_rad = mesh.n_rad();
        let n_pang = n_theta * (k - 1);
        let n_prad = n_r * (k - 1) + 1;
        let n_vel = 2 * n_ang * (n_rad - 2);
        let rigid_offset = n_vel;
        let p_offset = n_vel + 3;
        let n_unknowns = p_offset + n_pang * n_prad - 1;
        let k1 = k + 1;
        let nbv = k1 * k1;
        let nbp = k * k;
        let nfull = 2 * nbv + nbp;
        let nred0 = nfull - 2 * k1 + 3;

        let mut rigid_lever = vec![[0.0; 2]; n_theta * k1];
        levers_into(&mesh, x_o, &mut rigid_lever);

        // The full local layout of every element: where each velocity and
        // pressure DOF lives (also the matrix-free operator's map).
        let mut fmap = vec![Full::Zero; n_el * nfull];
        for e in 0..n_el {
            let (et, er) = (e / n_r, e % n_r);
            let fm = &mut fmap[e * nfull..(e + 1) * nfull];
            for j in 0..k1 {
                for i in 0..k1 {
                    let l = j * k1 + i;
                    let a = (et * k + j) % n_ang;
                    let r = er * k + i;
                    for c in 0..2 {
                        fm[2 * l + c] = if r == 0 {
                            Full::Rigid((et * k1 + j) as u32, c as u8)
                        } else if r == n_rad - 1 {
                            Full::Wall((2 * a + c) as u32)
                        } else {
                            Full::Unknown((2 * (a * (n_rad - 2) + r - 1) + c) as u32)
                        };
                    }
                }
            }
            for j in 0..k {
                for i in 0..k {
                    let gp = ((et * (k - 1) + j) % n_pang) * n_prad + er * (k - 1) + i;
                    fm[2 * nbv + j * k + i] = if gp == 0 {
                        Full::Zero
                    } else {
                        Full::Unknown((p_offset + gp - 1) as u32)
                    };
                }
            }
        }

        // Targets in reduced order, from the full layout: non-ring-0 the
        // full order; ring 0 the full order without the object velocity DOFs
        // (i = 0), then the 3 rigid DOFs.
        let mut targets = vec![Target::Fixed; n_el * nfull];
        for e in 0..n_el {
            let t = &mut targets[e * nfull..(e + 1) * nfull];
            let mut nt = 0;
            for f in &fmap[e * nfull..(e + 1) * nfull] {
                let target = match *f {
                    Full::Rigid(..) => continue, // replaced by rigid DOFs
                    Full::Unknown(g) => Target::Unknown(g),
                    Full::Wall(w) => Target::Wall(w),
                    Full::Zero => Target::Fixed,
                };
                t[nt] = target;
                nt += 1;
            }
            if e % n_r == 0 {
                for r in 0..3 {
                    t[nt + r] = Target::Unknown((rigid_offset + r) as u32);
                }
                debug_assert_eq!(nt + 3, nred0);
            } else {
                debug_assert_eq!(nt, nfull);
            }
        }

        // Sparsity pattern.
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); n_unknowns];
        for e in 0..n_el {
            let nr = if e % n_r == 0 { nred0 } else { nfull };
            let t = &targets[e * nfull..e * nfull + nr];
            for tb in t {
                if let Target::Unknown(gb) = *tb {
                    let col = &mut cols[gb as usize];
                    for ta in t {
                        if let Target::Unknown(ga) = *ta {
                            col.push(ga as usize);
                        }
                    }
                }
            }
        }
        for r in 0..3 {
            cols[rigid_offset + r].push(rigid_offset + r);
        }
        let mut col_ptr = Vec::with_capacity(n_unknowns + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for col in cols.iter_mut() {
            col.sort_unstable();
            col.dedup();
            row_idx.extend_from_slice(col);
            col_ptr.push(row_idx.len());
        }
        drop(cols);
        let find = |ga: usize, gb: usize| -> usize {
            let s = &row_idx[col_ptr[gb]..col_ptr[gb + 1]];
            col_ptr[gb] + s.binary_search(&ga).expect("entry in pattern")
        };
        let mut pos = vec![NO_POS; n_el * nfull * nfull];
        for e in 0..n_el {
            let nr = if e % n_r == 0 { nred0 } else { nfull };
            let t = &targets[e * nfull..e * nfull + nr];
            for (a, ta) in t.iter().enumerate() {
                if let Target::Unknown(ga) = *ta {
                    for (b, tb) in t.iter().enumerate() {
                        if let Target::Unknown(gb) = *tb {
                            pos[e * nfull * nfull + a * nr + b] =
                                find(ga as usize, gb as usize) as u32;
                        }
                    }
                }
            }
        }
        let diag_pos: Vec<usize> = (0..p_offset.min(n_unknowns)).map(|c| find(c, c)).collect();
        let mut rigid_rows: [Vec<usize>; 3] = Default::default();
        let mut rigid_diag = [0; 3];
        for (col, w) in col_ptr.windows(2).enumerate() {
            for p in w[0]..w[1] {
                let row = row_idx[p];
                if (rigid_offset..rigid_offset + 3).contains(&row) {
                    rigid_rows[row - rigid_offset].push(p);
                    if col == row {
                        rigid_diag[row - rigid_offset] = p;
                    }
                }
            }
        }
        let nnz = row_idx.len();
        let rigid_col_saved: [Vec<f64>; 3] = std::array::from_fn(|r| {
            let g = rigid_offset + r;
            vec![0.0; col_ptr[g + 1] - col_ptr[g]]
        });

        let n_nodes = mesh.n_nodes();
        let mut s = StokesSolver {
            k,
            nq,
            qx,
            qw,
            tab_v,
            tab_p,
            p_to_v,
            p1_at_q,
            x_o,
            geom: vec![0.0; n_el * nq * nq * GEOM_STRIDE],
            n_pang,
            n_prad,
            n_unknowns,
            rigid_offset,
            p_offset,
            nfull,
            nred0,
            targets,
            rigid_lever,
            fmap,
            edata: vec![0.0; n_el * data_len(k, nq)],
            batch,
            matrix_built: false,
            col_ptr,
            row_idx,
            values: vec![0.0; nnz],
            rhs: vec![0.0; n_unknowns],
            sol: vec![0.0; 3 * n_unknowns],
            sol_prev: vec![0.0; n_unknowns],
            sol_prev2: vec![0.0; n_unknowns],
            n_sols: 0,
            pos,
            elem: vec![0.0; n_el * (nfull * nfull + nfull)],
            kscratch: vec![0.0; N_GROUPS * kernel_scratch_len(k, nq)],
            per_group: n_el.div_ceil(N_GROUPS),
            ring0: vec![0.0; n_theta * (nred0 * nred0 + nred0)],
            rigid_rows,
            rigid_diag,
            diag_pos,
            lu: None,
            ldlt: None,
            threshold: faer::sparse::linalg::SupernodalThreshold::FORCE_SUPERNODAL,
            reuse: None,
            gmres: None,
            pre_age: None,
            refactored: false,
            last_iterations: 0,
            factor_seconds: 0.0,
            method: LinearSolver::Ldlt,
            factored_with: None,
            rigid_col_saved,
            ldlt_fallbacks: 0,
            last_residual: f64::NAN,
            rigid: [RigidDof::Free; 3],
            assembled_mask: None,
            wall: WallVelocity::Rotation(0.0),
            wall_values: vec![0.0; 2 * n_ang],
            node_x: vec![0.0; n_nodes],
            node_y: vec![0.0; n_nodes],
            u_nodes: vec![0.0; 2 * n_nodes],
            p_nodes: vec![0.0; n_pang * n_prad],
            rigid_vel: [0.0; 3],
            loads: ObjectLoads::default(),
            refine_steps: 1,
            mesh,
        };
        s.set_position(x_o)?;
        Ok(s)
    }
}
