// Crash-safe file replacement: write a temporary file, fsync it, rename it over the target,
// fsync the directory. After a crash at any point the target holds either its old or its new
// content, never a mix (POSIX rename is atomic within one file system).
//
// Temporary names are "." + target name + ".tmp." + a process-unique number, in the target's
// directory (so the rename never crosses file systems); is_temporary_name() recognises them so
// that a start-up scan can delete the leftovers of a crash.
#pragma once

#include <cstddef>
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

namespace brainshift::server {

// A fresh temporary path beside `target` (the file is not created).
std::filesystem::path temporary_path_for(const std::filesystem::path& target);
bool is_temporary_name(std::string_view file_name);

// Writes `pieces` in order to `target` atomically. Throws std::runtime_error naming the path.
void write_file_atomically(const std::filesystem::path& target,
                           const std::vector<std::span<const std::byte>>& pieces);

// Makes an already written `temporary` file the new `target`: fsync, rename, fsync the
// directory. Throws std::runtime_error naming the paths (then `temporary` is left in place).
void commit_file(const std::filesystem::path& temporary, const std::filesystem::path& target);

}  // namespace brainshift::server
