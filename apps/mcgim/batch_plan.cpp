#include "batch_plan.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "build_one.h"
#include "mcgim_file.h"
#include "mesh.h"
#include "texture.h"

namespace mcgim::cli {

namespace {

namespace fs = std::filesystem;

constexpr size_t kMaxShards = 1000000;

// A mesh found: its path as the batch names it, and its path below the folder the outputs mirror.
struct Found {
  std::string input;
  fs::path relative;
};

// `folder` without a trailing separator ("meshes/" → "meshes"), so that paths below it are relative to it.
fs::path withoutTrailingSeparator(const std::string& folder) {
  fs::path p(folder);
  return !p.has_filename() && p.has_relative_path() ? p.parent_path() : p;
}

// Every mesh file below `folder`, sorted by its path below it.
Result<std::vector<Found>> listFolder(const std::string& folder) {
  const fs::path root = withoutTrailingSeparator(folder);
  auto unreadable = [&](const std::error_code& ec) {
    return makeError(ErrorCode::BadInput, folder + ": cannot read the folder: " + ec.message());
  };
  std::vector<Found> found;
  std::error_code ec;
  fs::recursive_directory_iterator it(root, fs::directory_options::skip_permission_denied, ec), end;
  if (ec) return unreadable(ec);
  while (it != end) {
    std::error_code file_ec;
    if (it->is_regular_file(file_ec) && isMeshPath(it->path().string()))
      found.push_back({it->path().string(), it->path().lexically_relative(root)});
    it.increment(ec);
    if (ec) return unreadable(ec);
  }
  std::sort(found.begin(), found.end(),
            [](const Found& a, const Found& b) { return a.relative.generic_string() < b.relative.generic_string(); });
  return found;
}

// True when every element of `folder` starts `path`.
bool isBelow(const fs::path& path, const fs::path& folder) {
  auto [f, p] = std::mismatch(folder.begin(), folder.end(), path.begin(), path.end());
  return f == folder.end();
}

// The entries of a list file, relative ones resolved against its folder, each below the deepest folder that holds
// them all.
Result<std::vector<Found>> listFile(const std::string& list) {
  std::ifstream in(list);
  if (!in) return makeError(ErrorCode::BadInput, list + ": cannot open: " + std::strerror(errno));
  const fs::path folder = fs::path(list).parent_path();
  std::vector<std::string> inputs;
  std::string line;
  while (std::getline(in, line)) {
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::string entry = line.substr(first, line.find_last_not_of(" \t\r") + 1 - first);
    inputs.push_back(fs::path(entry).is_absolute() ? entry : (folder / entry).string());
  }
  if (in.bad()) return makeError(ErrorCode::BadInput, list + ": cannot read");
  std::vector<fs::path> absolute;
  for (const std::string& input : inputs) {
    std::error_code ec;
    absolute.push_back(fs::absolute(input, ec).lexically_normal());
  }
  std::vector<Found> found;
  if (inputs.empty()) return found;
  fs::path base = absolute.front().parent_path();
  for (const fs::path& a : absolute)
    while (!isBelow(a, base) && base.has_relative_path()) base = base.parent_path();
  for (size_t k = 0; k < inputs.size(); ++k) found.push_back({inputs[k], absolute[k].lexically_relative(base)});
  return found;
}

// The items of `found`, in order, with their outputs and clashes.
std::vector<BatchItem> withOutputs(const std::vector<Found>& found, const std::string& out_dir,
                                   const std::string& extension) {
  std::vector<BatchItem> items;
  std::map<std::string, size_t> first;  // output → the first item that has it
  for (size_t k = 0; k < found.size(); ++k) {
    BatchItem item;
    item.index = k;
    item.input = found[k].input;
    fs::path relative = found[k].relative;
    relative.replace_extension(extension);
    item.output = (withoutTrailingSeparator(out_dir) / relative).string();
    if (auto [at, inserted] = first.emplace(item.output, k); !inserted) item.clashes = items[at->second].input;
    items.push_back(std::move(item));
  }
  return items;
}

// A whole number of at most 7 digits.
std::optional<size_t> wholeNumber(std::string_view text) {
  if (text.empty() || text.size() > 7) return std::nullopt;
  if (!std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; })) return std::nullopt;
  size_t value = 0;
  std::from_chars(text.data(), text.data() + text.size(), value);
  return value;
}

}  // namespace

Result<std::vector<BatchItem>> listBatch(const std::string& input, const std::string& out_dir,
                                         const std::string& extension) {
  std::error_code ec;
  const fs::file_status status = fs::status(input, ec);
  if (!fs::exists(status)) return makeError(ErrorCode::BadInput, input + ": no such file or folder");
  const bool folder = fs::is_directory(status);
  Result<std::vector<Found>> found = std::vector<Found>{};
  if (folder)
    found = listFolder(input);
  else if (isMeshPath(input))
    found = std::vector<Found>{{input, fs::path(input).filename()}};
  else
    found = listFile(input);
  if (!found) return found.error();
  if (found->empty())
    return makeError(ErrorCode::BadInput, input + (folder ? ": no mesh file (.obj .ply .off .gltf .glb) in the folder"
                                                          : ": lists no mesh file"));
  return withOutputs(*found, out_dir, extension);
}

Result<Shard> parseShard(const std::string& text) {
  const Error bad = makeError(ErrorCode::BadUsage, "--shard " + text +
                                                       ": expected I/N with 0 <= I < N, e.g. 0/4 (I counts from 0, "
                                                       "as Slurm's --array=0-3 does for N = 4)");
  const size_t slash = text.find('/');
  if (slash == std::string::npos) return bad;
  const std::string_view all(text);
  const std::optional<size_t> index = wholeNumber(all.substr(0, slash)), count = wholeNumber(all.substr(slash + 1));
  if (!index || !count || *count < 1 || *count > kMaxShards || *index >= *count) return bad;
  return Shard{*index, *count};
}

std::string staleness(const std::string& output, const std::string& source_hash, const std::string& build_options,
                      int normal_map) {
  std::error_code ec;
  if (!fs::exists(output, ec)) return "no output";
  auto attributes = readMcgimAttributes(output);
  if (!attributes) return "unreadable output: " + attributes.error().message;
  auto recorded = [&](const char* key) {
    auto it = attributes->find(key);
    return it == attributes->end() ? std::string() : it->second;
  };
  if (recorded(kSourceHashAttribute).empty()) return "no source hash recorded";
  if (recorded(kSourceHashAttribute) != source_hash) return "source changed";
  if (recorded(kBuildOptionsAttribute) != build_options) return "options changed";
  auto levels = readMcgimLevels(output);
  if (!levels) return "corrupt output: " + levels.error().message;
  for (size_t k = 0; normal_map > 0 && k < levels->size(); ++k)
    if (const std::string map = normalMapPath(output, k); !fs::is_regular_file(map, ec))
      return "normal map missing: " + map;
  return {};
}

size_t removeStaleTemporaries(const std::string& out_dir, const std::vector<BatchItem>& items) {
  std::set<std::string> owned;
  for (const BatchItem& item : items) {
    owned.insert(fs::path(item.output).lexically_normal().string());
    for (size_t k = 0; k < kMaxLevels; ++k)
      owned.insert(fs::path(normalMapPath(item.output, k)).lexically_normal().string());
  }
  constexpr std::string_view kTemporary = ".tmp-";  // AtomicFile's suffix: ".tmp-" and 6 characters
  size_t removed = 0;
  std::error_code ec;
  fs::recursive_directory_iterator it(withoutTrailingSeparator(out_dir), fs::directory_options::skip_permission_denied,
                                      ec),
      end;
  for (; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const size_t at = name.rfind(kTemporary);
    if (at == std::string::npos || name.size() != at + kTemporary.size() + 6) continue;
    const fs::path target = (it->path().parent_path() / name.substr(0, at)).lexically_normal();
    std::error_code remove_ec;
    if (owned.count(target.string()) && fs::remove(it->path(), remove_ec)) ++removed;
  }
  return removed;
}

}  // namespace mcgim::cli
