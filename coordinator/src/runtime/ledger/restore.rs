//! Restoring a ledger from a killed run's file: committed units with their exact sums, the
//! checkpoints of replicas in progress, and the progress records of units begun.

use super::*;

impl Ledger {
    /// Marks the pending unit of `point` with realizations `first..first + realizations`
    /// committed with the exact `sums` it committed before (per observable and batch, as in
    /// [`Committed::sums`]): a unit kept from a killed run's file.
    pub fn restore(
        &mut self,
        point: u32,
        first: u64,
        realizations: u64,
        sums: &[Vec<Option<BinSums>>],
    ) -> Result<(), LedgerError> {
        let bad = |reason: String| LedgerError::Malformed { unit: 0, reason };
        let i = self
            .units
            .iter()
            .position(|u| {
                u.point == point && u.first_realization == first && u.realizations == realizations
            })
            .ok_or_else(|| {
                bad(format!(
                    "no unit of point {point} with realizations {first}..{}",
                    first + realizations
                ))
            })?;
        if self.state[i] != UnitState::Pending {
            return Err(bad(format!("unit {i} restored twice")));
        }
        let shape = &self.shapes[point as usize];
        let fits = sums.len() == shape.len()
            && sums.iter().zip(shape).all(|(parts, &bins)| {
                parts.len() == BATCHES && parts.iter().flatten().all(|b| b.len() == bins)
            });
        if !fits {
            return Err(bad(format!("sums of unit {i} have the wrong shape")));
        }
        self.pending.retain(|&u| u != i as u64);
        self.add_sums(point as usize, sums);
        self.state[i] = UnitState::Committed;
        self.committed += 1;
        self.realizations_received += realizations;
        Ok(())
    }

    /// Continues realization `c.realization` of point `c.point` from a checkpoint a killed
    /// run's file kept (`c` joined from step 0, [`CheckpointRecord::join`]): the pending unit
    /// that holds it will resume from it, if the realization is the unit's first or the one
    /// after the unit's restored progress ([`Ledger::restore_progress`], called first).
    /// Returns false (and changes nothing) otherwise: the unit's earlier realizations would be
    /// missing.
    pub fn restore_checkpoint(&mut self, c: &CheckpointRecord) -> bool {
        let Some(i) = self.units.iter().position(|u| {
            u.point == c.point
                && (u.first_realization..u.first_realization + u.realizations)
                    .contains(&c.realization)
        }) else {
            return false;
        };
        if self.state[i] != UnitState::Pending || c.from_step != 0 {
            return false;
        }
        let resume = Resume {
            envelope: c.envelope().to_bytes(),
            digest: c.digest,
            step: c.step,
            current: c.values.clone(),
        };
        match self.partial.get_mut(&(i as u64)) {
            // the unit's earlier realizations are restored ([`Ledger::restore_progress`]),
            // and this is the one after them
            Some(p) if p.next_realization == c.realization && p.resume.is_none() => {
                p.blobs.extend(c.blobs.iter().cloned());
                p.resume = Some(resume);
            }
            None if self.units[i].first_realization == c.realization => {
                let observables = self.shapes[c.point as usize].len();
                self.partial.insert(
                    i as u64,
                    Partial {
                        staging: vec![vec![None; BATCHES]; observables],
                        next_realization: c.realization,
                        digests: Vec::new(),
                        compute_ns: 0,
                        traces: Vec::new(),
                        blobs: c.blobs.clone(),
                        resume: Some(resume),
                    },
                );
            }
            _ => return false,
        }
        self.resumed_from_checkpoint += 1;
        self.steps_kept += c.step;
        true
    }

    /// Continues a unit from the [`UnitProgress`] a killed run's file kept: its completed
    /// realizations count, and its lease starts at `next_realization`. Returns false (and
    /// changes nothing) if the unit is not pending or the record does not fit it.
    pub fn restore_progress(&mut self, u: &UnitProgress) -> bool {
        let Some(i) = self.units.iter().position(|x| {
            x.point == u.point
                && x.first_realization == u.first_realization
                && x.realizations == u.realizations
        }) else {
            return false;
        };
        let shape = &self.shapes[u.point as usize];
        let fits = u.sums.len() == shape.len()
            && u.sums.iter().zip(shape).all(|(parts, &bins)| {
                parts.len() == BATCHES && parts.iter().flatten().all(|b| b.len() == bins)
            })
            && u.next_realization == u.first_realization + u.digests.len() as u64
            && u.next_realization < u.first_realization + u.realizations;
        if self.state[i] != UnitState::Pending || self.partial.contains_key(&(i as u64)) || !fits {
            return false;
        }
        self.units_resumed += 1;
        self.realizations_kept += u.digests.len() as u64;
        self.partial.insert(
            i as u64,
            Partial {
                staging: u.sums.clone(),
                next_realization: u.next_realization,
                digests: u.digests.clone(),
                compute_ns: u.compute_ns,
                traces: u.traces.clone(),
                blobs: u.blobs.clone(),
                resume: None,
            },
        );
        true
    }
}
