// What `mcgim batch` builds: the meshes of a folder or a list file, where each one's MCGIM goes, the shard a
// process takes, and whether an output already written is up to date.
#pragma once

#include <string>
#include <vector>

#include "common.h"

namespace mcgim::cli {

struct BatchItem {
  size_t index = 0;     // in the order of the whole set (a folder's: by path; a list's: as listed), from 0
  std::string input;    // the mesh file: DIR/RELATIVE, or the list's entry (relative to the list's folder)
  std::string output;   // OUT_DIR/RELATIVE with the extension replaced (.exr or .mcz)
  std::string clashes;  // the input of an earlier item with the same output (then this one is not built)
};

// Every mesh of `input` with its output below `out_dir`, extension `extension` (".exr" or ".mcz"):
//  - a folder: every file loadMesh reads (isMeshPath), searched recursively (directory links not followed),
//    sorted by path below the folder (byte order), which the outputs mirror below out_dir;
//  - else a list file: one path a line (relative to the list's folder), in the list's order, surrounding blanks
//    trimmed, empty lines and lines starting with '#' skipped; the outputs mirror the paths below the deepest
//    folder that holds every listed file.
// An output that an earlier item already has (equal stems of two formats, a file listed twice) is noted in
// `clashes`. Errors (BadInput, exit code 2): `input` missing or unreadable, or naming no mesh.
Result<std::vector<BatchItem>> listBatch(const std::string& input, const std::string& out_dir,
                                         const std::string& extension);

// A process's part of the set: the items whose index % count == index.
struct Shard {
  size_t index = 0, count = 1;
};
// "I/N" with 0 <= I < N (both whole numbers, N at most 1,000,000); BadUsage "--shard TEXT: ..." otherwise.
Result<Shard> parseShard(const std::string& text);

// What an up-to-date output needs: the header of `output` records `source_hash` and `build_options`
// (readMcgimAttributes), every level reads and checks (readMcgimLevels), and with `normal_map` > 0 each level's
// normal map exists. Empty when it is up to date, else why not: "no output", "unreadable output: WHY", "source
// changed", "options changed", "corrupt output: WHY", "normal map missing: PATH".
std::string staleness(const std::string& output, const std::string& source_hash, const std::string& build_options,
                      int normal_map);

// OUT.tmp-XXXXXX files that a killed build of one of `items` left below `out_dir` (beside an output or one of
// its normal maps), removed; how many were.
size_t removeStaleTemporaries(const std::string& out_dir, const std::vector<BatchItem>& items);

}  // namespace mcgim::cli
