#include "stylefill/corpus/importer.hpp"

#include <omp.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <optional>

#include "stylefill/bvh/reader.hpp"
#include "stylefill/motion/builder.hpp"

namespace stylefill::corpus {

namespace fs = std::filesystem;

namespace {

bool has_bvh_extension(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".bvh";
}

// Problems of one file; anything else (the database failing) stops the import.
bool is_file_problem(const Error& e) { return e.code != ErrorCode::database && e.code != ErrorCode::internal; }

std::string stored_path(const std::string& file) {
  std::error_code ec;
  const fs::path abs = fs::absolute(file, ec);
  return ec ? file : abs.lexically_normal().string();
}

bool cancelled(const ImportOptions& o) { return o.cancel && o.cancel->load(); }

void set_result(FileResult& r, const InsertOutcome& o, ImportReport& rep) {
  r.clip_id = o.clip_id;
  r.status = o.duplicate ? FileStatus::duplicate : FileStatus::imported;
  r.replaced = o.replaced;
  ++(o.duplicate ? rep.skipped : rep.imported);
  rep.replaced += o.replaced != 0;
}

void reject(FileResult& r, Error e, ImportReport& rep) {
  r.status = FileStatus::rejected;
  r.error = std::move(e);
  ++rep.rejected;
}

NewClip new_clip(const ParsedClip& p, const std::string& file, bool replace) {
  NewClip c;
  c.replace = replace;
  c.animation = &p.animation;
  c.labels = p.labels;
  c.origin = Origin::captured;
  c.source_path = stored_path(file);
  return c;
}

// Files parsed per round: four per thread, in parallel (each file's reading and
// building is its own), then stored one by one in the order given. The parsed clips
// held at once are a round's, a few per thread.
std::size_t parse_round() { return 4 * static_cast<std::size_t>(std::max(1, omp_get_max_threads())); }

// read_clip of files[begin, end), in parallel; out[k] is file begin + k. Once the
// import is cancelled the files not started are left unparsed (nullopt).
void parse_chunk(const ImportReport& rep, std::size_t begin, std::size_t end, const Labeler& labeler,
                 const ImportOptions& o, std::vector<std::optional<Result<ParsedClip>>>& out) {
  out.clear();
  out.resize(end - begin);
#pragma omp parallel for schedule(dynamic)
  for (int k = 0; k < static_cast<int>(end - begin); ++k)
    if (!cancelled(o)) out[k] = read_clip(rep.files[begin + k].file, labeler);
}

Result<ImportReport> import_each(Corpus& corpus, ImportReport rep, const Labeler& labeler, const ImportOptions& o) {
  const std::size_t n = rep.files.size();
  std::vector<std::optional<Result<ParsedClip>>> parsed;
  const std::size_t round = parse_round();
  for (std::size_t begin = 0; begin < n && !rep.interrupted; begin += round) {
    if (cancelled(o)) {
      rep.interrupted = true;
      break;
    }
    const std::size_t end = std::min(n, begin + round);
    parse_chunk(rep, begin, end, labeler, o, parsed);
    for (std::size_t i = begin; i < end; ++i) {
      if (cancelled(o) || !parsed[i - begin]) {  // files parsed but not stored are not looked at either
        rep.interrupted = true;
        break;
      }
      FileResult& r = rep.files[i];
      Result<ParsedClip>& clip = *parsed[i - begin];
      if (!clip.ok()) {
        reject(r, clip.take_error(), rep);
      } else {
        auto outcome = corpus.insert_clip(new_clip(*clip, r.file, o.replace));
        if (outcome.ok()) {
          set_result(r, *outcome, rep);
          if (o.stored && !outcome->duplicate) o.stored(*outcome, clip->labels, clip->animation);
        } else if (is_file_problem(outcome.error())) {
          Error e = outcome.take_error();
          e.file = r.file;  // as the user named it, like the parse errors
          reject(r, std::move(e), rep);
        } else {
          return outcome.take_error();
        }
      }
      parsed[i - begin].reset();  // its frames are stored
      if (o.progress) o.progress(i + 1, n);
    }
  }
  return rep;
}

Result<ImportReport> import_all_or_nothing(Corpus& corpus, ImportReport rep, const Labeler& labeler,
                                           const ImportOptions& o) {
  const std::size_t n = rep.files.size();
  std::vector<ParsedClip> parsed;
  std::vector<std::size_t> index;  // rep.files index of parsed[k]
  std::vector<std::optional<Result<ParsedClip>>> chunk;
  const std::size_t round = parse_round();
  for (std::size_t begin = 0; begin < n; begin += round) {
    const std::size_t end = std::min(n, begin + round);
    if (!cancelled(o)) parse_chunk(rep, begin, end, labeler, o, chunk);
    if (cancelled(o)) {
      rep.interrupted = true;
      return rep;
    }
    for (std::size_t i = begin; i < end; ++i) {
      Result<ParsedClip>& p = *chunk[i - begin];
      if (p.ok()) {
        parsed.push_back(std::move(p).value());
        index.push_back(i);
      } else {
        reject(rep.files[i], p.take_error(), rep);
      }
      if (o.progress) o.progress(i + 1, n);
    }
  }
  if (rep.rejected > 0) return rep;
  if (cancelled(o)) {  // after the last round's parse, before the one commit
    rep.interrupted = true;
    return rep;
  }
  std::vector<NewClip> clips;
  clips.reserve(parsed.size());
  for (std::size_t k = 0; k < parsed.size(); ++k) clips.push_back(new_clip(parsed[k], rep.files[index[k]].file, o.replace));
  auto outcomes = corpus.insert_clips(clips);
  if (!outcomes.ok()) {
    if (!is_file_problem(outcomes.error())) return outcomes.take_error();
    // The error names the clip's stored source path; mark that file, the rest stay not_imported.
    Error e = outcomes.take_error();
    for (std::size_t k = 0; k < clips.size(); ++k)
      if (clips[k].source_path == e.file) {
        e.file = rep.files[index[k]].file;
        reject(rep.files[index[k]], std::move(e), rep);
        return rep;
      }
    reject(rep.files[index.front()], std::move(e), rep);
    return rep;
  }
  for (std::size_t k = 0; k < outcomes->size(); ++k) {
    set_result(rep.files[index[k]], (*outcomes)[k], rep);
    if (o.stored && !(*outcomes)[k].duplicate) o.stored((*outcomes)[k], parsed[k].labels, parsed[k].animation);
  }
  return rep;
}

}  // namespace

Result<std::vector<std::string>> collect_bvh_files(const std::vector<std::string>& paths) {
  std::vector<std::string> out;
  for (const std::string& p : paths) {
    std::error_code ec;
    const fs::file_status st = fs::status(p, ec);
    if (!fs::exists(st)) return make_error(ErrorCode::not_found, "no such file or folder", p);
    if (!fs::is_directory(st)) {
      out.push_back(p);
      continue;
    }
    fs::recursive_directory_iterator it(p, fs::directory_options::skip_permission_denied, ec), end;
    if (ec) return make_error(ErrorCode::io, "cannot list folder: " + ec.message(), p);
    for (; it != end; it.increment(ec)) {
      if (ec) break;
      if (it->is_regular_file(ec) && has_bvh_extension(it->path())) out.push_back(it->path().string());
    }
    if (ec) return make_error(ErrorCode::io, "cannot list folder: " + ec.message(), p);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

Result<ParsedClip> read_clip(const std::string& file, const Labeler& labeler) {
  ParsedClip p;
  SF_ASSIGN(p.labels, labeler.label(file));
  bvh::ReaderLimits limits;
  limits.storable_joint_names = true;  // every name exports byte for byte ("mixamorig:Hips" too)
  SF_ASSIGN(const bvh::BvhDocument doc, bvh::read_bvh_file(file, limits));
  SF_ASSIGN(p.animation, motion::build_animation(doc));
  return p;
}

Result<ImportReport> import_files(Corpus& corpus, std::span<const std::string> files, const Labeler& labeler,
                                  const ImportOptions& options) {
  ImportReport rep;
  for (const std::string& f : files) rep.files.push_back(FileResult{f, FileStatus::not_imported, 0, 0, std::nullopt});
  if (options.strict) return import_all_or_nothing(corpus, std::move(rep), labeler, options);
  return import_each(corpus, std::move(rep), labeler, options);
}

}  // namespace stylefill::corpus
