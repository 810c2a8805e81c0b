// The diagnosis's output: diagnosis.json (the schema of docs/diagnosis.md), report.md, and the per-trial series the
// figures are drawn from (scripts/plot_diagnosis.py turns them into PNGs).
#pragma once

#include <string>
#include <vector>

#include "granular_hopper/diagnosis/diagnose.h"

namespace granular_hopper::diagnosis {

/// The diagnosis as JSON; numbers that are not finite (a held-out score of a single trial) are null.
std::string DiagnosisJson(const Diagnosis& d, const Dataset& data);

/// The report: verdict, where the mismatch is, what was tried and why it was kept or not, the fits before and
/// after, and the figures (named; drawn by the plot script).
std::string DiagnosisReport(const Diagnosis& d, const Dataset& data);

/// Writes text to path; throws std::runtime_error naming the path if it cannot.
void WriteTextFile(const std::string& path, const std::string& text);

/// Creates dir if needed and checks that files can be written there, before any analysis: throws
/// std::runtime_error naming the directory and the reason.
void CheckOutputDirectory(const std::string& dir);
/// Writes dir/diagnosis.json, dir/report.md, dir/series_<k>.csv for trial k (t, phase, then per channel: recorded,
/// baseline, recalibrated, final model, and the held-out predictions of the recalibrated and final families), and
/// the models as configs the simulator runs: dir/recalibrated.yaml (the existing parameters re-fitted) and
/// dir/augmented.yaml (the final model, with the terms found). Creates dir if needed; throws std::runtime_error
/// naming a file it cannot write.
void WriteDiagnosis(const std::string& dir, const Diagnosis& d, const Dataset& data);

}  // namespace granular_hopper::diagnosis
