#pragma once
// Where a program writes, checked before it starts the work: a run never does its work and
// then finds it cannot keep it, never writes into its own input, and never mixes its outputs
// with an earlier run's.

#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace terrascope {

// A folder the program fills, made when missing. IoError, naming it and why, when it is a file,
// is an input or lies inside one, cannot be made or written, or already holds something. With
// `force` the folder may hold things: the names in `outputs` (what this program writes there;
// files or folders) are removed first, so nothing of an earlier run stays beside the new one,
// and anything else is left alone.
void prepare_output_folder(const std::filesystem::path& folder, std::span<const std::filesystem::path> inputs,
                           bool force, std::span<const std::string> outputs);

// A file the program writes (created or replaced): IoError when it is a folder, is an input or
// lies inside one, or its folder is missing (and cannot be made) or cannot be written.
void check_output_file(const std::filesystem::path& file, std::span<const std::filesystem::path> inputs);

}  // namespace terrascope
