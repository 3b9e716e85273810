//! Assembly of the Stokes system: the element data at the quadrature points
//! for a forcing, and, only on the steps that factor, the element matrices
//! (the kernels of [`super::kernels`]) scattered into the global matrix
//! through precomputed positions.

use super::*;

impl StokesSolver {
    /// Assemble the system in place for the given forcing (no allocation).
    pub fn assemble(&mut self, forcing: &Forcing<'_>) -> Result<()> {
        let nqt = self.n_quadrature();
        for (name, v, w) in [
            ("S", forcing.s, 5),
            ("sigma_f", forcing.sigma_f, 3),
            ("body force", forcing.body, 2),
        ] {
            if let Some(v) = v
                && v.len() != w * nqt
            {
                return Err(StokesError::Length {
                    name,
                    got: v.len(),
                    want: w * nqt,
                });
            }
        }
        let nq2 = self.nq * self.nq;
        let k = self.k;
        {
            let geom = &self.geom;
            let tv = &self.tab_v;
            let dl = data_len(k, self.nq);
            self.edata
                .par_chunks_mut(dl)
                .enumerate()
                .for_each(|(e, data)| {
                    let rng = e * nq2..(e + 1) * nq2;
                    prepare_kernel(
                        k,
                        tv,
                        &geom[rng.start * GEOM_STRIDE..rng.end * GEOM_STRIDE],
                        forcing.beta,
                        forcing.s.map(|s| &s[rng.start * 5..rng.end * 5]),
                        forcing.body.map(|s| &s[rng.start * 2..rng.end * 2]),
                        data,
                    );
                });
            if let Some(sg) = forcing.sigma_f {
                self.batch
                    .subtract_stress(geom, sg, &mut self.edata, dl, self.nfull);
            }
        }
        let mask = Some(std::array::from_fn(|r| self.rigid[r].is_free()));
        if mask != self.assembled_mask {
            // a factorization with other free DOFs cannot precondition
            self.pre_age = None;
        }
        self.assembled_mask = mask;
        self.factored_with = None;
        self.matrix_built = false;
        // The matrix is formed only when a factorization needs it: a solve
        // that reuses an older factorization applies the operator
        // matrix-free.
        if !self.can_reuse() {
            self.build_matrix();
        }
        Ok(())
    }

    /// Whether the next solve may reuse the held factorization.
    pub(super) fn can_reuse(&self) -> bool {
        match (self.reuse, self.pre_age) {
            (Some(r), Some(age)) => age < r.max_age && self.ldlt.is_some(),
            _ => false,
        }
    }

    /// Element matrices from the prepared data, the ring-0 reduction to the
    /// rigid DOFs, the scatter into the global matrix and right-hand side,
    /// and the prescribed rigid DOFs.
    pub(super) fn build_matrix(&mut self) {
        if self.matrix_built {
            return;
        }
        let nfull = self.nfull;
        let nq2 = self.nq * self.nq;
        let k = self.k;
        let stride = nfull * nfull + nfull;
        {
            let edata = &self.edata;
            let (geom, tv, tp) = (&self.geom, &self.tab_v, &self.tab_p);
            let dl = data_len(k, self.nq);
            let gl = nq2 * GEOM_STRIDE;
            let pg = self.per_group;
            let sl = kernel_scratch_len(k, self.nq);
            self.elem
                .par_chunks_mut(stride * pg)
                .zip(self.kscratch.par_chunks_mut(sl))
                .enumerate()
                .for_each(|(gi, (bufs, scratch))| {
                    for (el, buf) in bufs.chunks_mut(stride).enumerate() {
                        let e = gi * pg + el;
                        matrix_kernel(
                            k,
                            tv,
                            tp,
                            &geom[e * gl..(e + 1) * gl],
                            &edata[e * dl..(e + 1) * dl],
                            buf,
                            scratch,
                        );
                    }
                });
        }
        // Ring-0 reduction to the rigid DOFs.
        {
            let nred0 = self.nred0;
            let n_r = self.mesh.n_r;
            let elem = &self.elem;
            let lever = &self.rigid_lever;
            self.ring0
                .par_chunks_mut(nred0 * nred0 + nred0)
                .enumerate()
                .for_each(|(et, out)| {
                    let e = et * n_r;
                    reduce_ring0(
                        k,
                        &elem[e * stride..(e + 1) * stride],
                        &lever[et * (k + 1)..(et + 1) * (k + 1)],
                        out,
                    );
                });
        }
        // Sequential scatter.
        self.values.fill(0.0);
        self.rhs.fill(0.0);
        let n_r = self.mesh.n_r;
        for e in 0..self.mesh.n_elements() {
            let (nr, kmat, f) = if e % n_r == 0 {
                let et = e / n_r;
                let s = self.nred0 * self.nred0 + self.nred0;
                let b = &self.ring0[et * s..(et + 1) * s];
                let n2 = self.nred0 * self.nred0;
                (self.nred0, &b[..n2], &b[n2..])
            } else {
                let b = &self.elem[e * stride..(e + 1) * stride];
                (nfull, &b[..nfull * nfull], &b[nfull * nfull..])
            };
            let t = &self.targets[e * nfull..e * nfull + nr];
            let pos = &self.pos[e * nfull * nfull..e * nfull * nfull + nr * nr];
            // `pos` is NO_POS exactly where the column is not an unknown.
            let walls = t.iter().any(|x| matches!(x, Target::Wall(_)));
            for a in 0..nr {
                if let Target::Unknown(ga) = t[a] {
                    let krow = &kmat[a * nr..(a + 1) * nr];
                    for (&p, &kab) in pos[a * nr..(a + 1) * nr].iter().zip(krow) {
                        if p != NO_POS {
                            self.values[p as usize] += kab;
                        }
                    }
                    let mut r = f[a];
                    if walls {
                        for (tb, &kab) in t.iter().zip(krow) {
                            if let Target::Wall(w) = *tb {
                                r -= kab * self.wall_values[w as usize];
                            }
                        }
                    }
                    self.rhs[ga as usize] += r;
                }
            }
        }
        // Prescribed rigid DOFs: save the column (lifted to the right-hand
        // side at solve time), then make row and column those of the
        // identity, which keeps the matrix symmetric.
        for r in 0..3 {
            if !self.rigid[r].is_free() {
                let g = self.rigid_offset + r;
                let (c0, c1) = (self.col_ptr[g], self.col_ptr[g + 1]);
                self.rigid_col_saved[r].copy_from_slice(&self.values[c0..c1]);
                self.values[c0..c1].fill(0.0);
                for &p in &self.rigid_rows[r] {
                    self.values[p] = 0.0;
                }
                self.values[self.rigid_diag[r]] = 1.0;
            }
        }
        self.matrix_built = true;
    }
}
