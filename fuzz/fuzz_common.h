// Shared helpers of the libFuzzer targets: a scratch folder per process, and the rule that an exception derived from
// std::exception (InputError, std::invalid_argument, std::runtime_error, ...) is the expected answer to bad input.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace pcl_cad_tracking_fuzz {

/** The folder this process writes its inputs to: a fresh mkdtemp() folder under $TMPDIR (or /tmp), created on first
 * use and removed when the process exits normally. Several fuzzer processes never share one. */
const std::string&
scratchDir();

/** Writes `size` bytes to scratchDir()/name (replacing the file) and returns its path. Aborts when the write fails,
 * since then the target would test nothing. */
std::string
writeScratchFile(const std::string& name, const std::uint8_t* data, std::size_t size);

/** Copies the folder `from` into scratchDir()/name when `from` exists (for files that inputs may include). */
void
copyFolderIntoScratch(const std::string& from, const std::string& name);

/** Runs `call`; an exception derived from std::exception is the expected outcome for bad input and is swallowed.
 * Anything else (a crash, an abort, a sanitizer report, a hang, an allocation beyond -rss_limit_mb, an exception
 * of another type) propagates to libFuzzer as a finding. */
void
expectInputErrors(const std::function<void()>& call);

} // namespace pcl_cad_tracking_fuzz
