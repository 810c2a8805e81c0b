// LAMMPS as the DEM engine beyond one machine: the bed's preparation (the built-in engine's schedule) and the sweep's
// intrusions (pair_style granular with the same laws, step and force-driven flat plate) written as LAMMPS decks, run
// over MPI, and read back into the same bed and SweepTrial the built-in engine makes, so that the bed cache,
// sweep.csv, the figures, friction_table.yaml and the bags come out alike.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "granular_hopper/dem/bed.h"
#include "granular_hopper/dem/dem_plate.h"
#include "granular_hopper/dem/sweep.h"

namespace granular_hopper::dem {

/// The restitution to give LAMMPS' `damping tsuji`, whose polynomial fit of alpha(e) differs from the exact alpha
/// this project uses, so that both engines apply the same damping coefficient.
double LammpsRestitution(double alpha);

/// A `pair_style granular` model (pair_coeff or wall/gran arguments) with the grain's laws and this sliding friction:
/// hertz/material E e' nu, tangential mindlin, rolling sds, damping tsuji.
std::string LammpsGranularModel(const GrainSpec& grain, double friction);

/// Where each grain field goes in a LAMMPS run (the data file or a model coefficient), in GrainSpecFields() order.
/// A field missing here would leave LAMMPS on a default: the gtest changes each field and checks the deck follows.
const std::vector<std::pair<const char*, const char*>>& LammpsGrainFieldUse();

struct LammpsOptions {
  int ranks = 1;
  /// The MPI launcher before the LAMMPS binary; {ranks} is replaced (e.g. "srun -n {ranks}" on a cluster).
  std::string mpirun = "mpirun --allow-run-as-root --oversubscribe -np {ranks}";
  std::string lmp = "lmp";
  std::string work_dir;  // decks, data, logs and LAMMPS' outputs: bed/ and one directory per angle (created)
  /// Grains near the plate that may move with it are dumped every this many samples for the added-mass region (a
  /// few hundred grains each; the built-in engine measures it on every sample).
  int added_mass_every_samples = 1;
};

/// The argument vector that runs `deck` (in its directory) with the options' launcher (split at whitespace, {ranks}
/// filled in) and ranks; run as it is, no shell.
std::vector<std::string> LammpsArgv(const LammpsOptions& options, const std::string& deck, const std::string& log);
/// The same as one line, for messages.
std::string LammpsCommand(const LammpsOptions& options, const std::string& deck, const std::string& log);

/// Throws InvalidArgument naming the launcher or the LAMMPS binary if either is not found (checked before anything
/// long starts).
void RequireLammps(const LammpsOptions& options);

/// Writes the preparation of spec's bed as LAMMPS runs it, in dir: RandomCloud(spec) as a data file (grains type 1)
/// and a deck that runs every phase of PreparationSchedule(spec) with its laws, step and rest check (the container,
/// gravity and the packing drag as PrepareBed has them), printing a progress line per chunk, and dumps the grains.
void WriteLammpsPreparation(const BedSpec& spec, const std::string& dir);

/// The grains a LAMMPS preparation in dir dumped, in the cloud's order and at rest (velocities and spins zeroed, as
/// PrepareBed returns them). Throws std::runtime_error if the dump is missing, malformed or not `count` grains.
Particles ReadLammpsBed(const std::string& dir, std::size_t count);

/// Prepares spec's bed in LAMMPS over options.ranks MPI ranks, in options.work_dir + "/bed"; progress as PrepareBed
/// reports it (phase, fraction of the phase, kinetic energy per grain) after every chunk. A stop request ends LAMMPS at
/// its next output line (each chunk prints one) and throws core::Interrupted; std::runtime_error if LAMMPS fails
/// (naming its log). No checkpoints: a LAMMPS restart would not continue bit-identically.
Particles PrepareBedInLammps(const BedSpec& spec, const LammpsOptions& options, const BedProgress& progress = nullptr);

/// The BedEngine that prepares beds with PrepareBedInLammps and these options, named by its rank count (a bed made on
/// other ranks differs by rounding).
BedEngine LammpsBedEngine(const LammpsOptions& options);

/// One intrusion as LAMMPS runs it, from the plate resting on the bed (the state `plate` holds after Reset).
struct LammpsTrialDeck {
  double angle_deg = 90.0;
  core::KickoffProfile profile = core::PaperProfile(1.0);
  std::int64_t steps = 0;              // the whole trial
  std::int64_t sample_every = 1;       // steps between printed samples
  std::int64_t added_mass_every = 10;  // steps between near-plate dumps
  std::int64_t slice_every = 0;        // steps between band dumps (t_end / 2: mid and end of the drive)
  int progress_every = 1000;           // thermo lines [steps]
};

/// Writes the world (the plate resting on the bed) as a LAMMPS data file (grains type 1 with velocities and spins,
/// the plate's proxy type 2 carrying its mass) and the deck that runs the trial from it with config's laws and step;
/// both in dir.
void WriteLammpsTrial(const DemPlateConfig& config, const DemWorld& world, const LammpsTrialDeck& deck,
                      const std::string& dir);

/// Reads what a LAMMPS trial wrote in dir (samples, dumps) into a SweepTrial as RunSweep fills it; `plate` holds the
/// state LAMMPS started from (after Reset), which is the first sample. Throws std::runtime_error naming a missing or
/// malformed file.
SweepTrial ReadLammpsTrial(const DemPlate& plate, const LammpsTrialDeck& deck, const std::string& dir);

/// RunSweep with each angle's intrusion run in LAMMPS over options.ranks MPI ranks (the bed prepared by
/// config.bed_engine or read from the cache, and the plate rested by the built-in engine, as for RunSweep). Progress:
/// angle, fraction, wall s. Throws core::Interrupted on a stop request, std::runtime_error if LAMMPS fails (naming its
/// log).
std::vector<SweepTrial> RunLammpsSweep(const DemPlateConfig& config, const SweepOptions& options,
                                       const LammpsOptions& lammps, const SweepProgress& progress = nullptr,
                                       const DemProgress& bed_progress = nullptr);

}  // namespace granular_hopper::dem
