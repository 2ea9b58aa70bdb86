// The Python module `stylefill` (pybind11): a corpus opened read-only, its clips as
// NumPy arrays in the npz export's conventions (docs/FORMATS.md), for learning code
// that reads a corpus without exporting it first. Errors raise stylefill.Error with
// the library's message (file and reason).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <stdexcept>

#include "stylefill/corpus/corpus.hpp"
#include "stylefill/corpus/export.hpp"
#include "stylefill/dataset/clip_arrays.hpp"
#include "stylefill/generated/version.hpp"
#include "stylefill/transfer/settings.hpp"

namespace py = pybind11;
using namespace stylefill;

namespace {

// Raised as stylefill.Error (a RuntimeError) with "FILE[:LINE]: message".
struct CorpusError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

[[noreturn]] void raise(const Error& e) {
  std::string text = e.message;
  if (!e.file.empty()) text = e.file + (e.line > 0 ? ":" + std::to_string(e.line) : std::string()) + ": " + text;
  throw CorpusError(text);
}

template <class T>
T take(Result<T> r) {
  if (!r.ok()) raise(r.error());
  return std::move(r).value();
}

// A copy of `values` as a new array of `shape` (C order).
template <class T, class U = T>
py::array_t<T> array(const std::vector<U>& values, std::vector<py::ssize_t> shape) {
  py::array_t<T> a(shape);
  T* out = a.mutable_data();
  for (std::size_t i = 0; i < values.size(); ++i) out[i] = static_cast<T>(values[i]);
  return a;
}

// The clip's entry of an export manifest (corpus::manifest_entry) as a dict.
py::dict record_dict(const corpus::ClipRecord& r) {
  return py::module_::import("json").attr("loads")(corpus::manifest_entry(r, "", std::nullopt).dump());
}

py::dict skeleton_dict(const motion::Skeleton& sk) {
  const int J = sk.joint_count();
  std::vector<std::string> names;
  std::vector<int> parents;
  std::vector<double> offsets;
  std::vector<std::vector<std::string>> channels;
  py::list end_sites;
  for (int j = 0; j < J; ++j) {
    names.push_back(sk.joint(j).name);
    parents.push_back(sk.parent(j));
    for (int k = 0; k < 3; ++k) offsets.push_back(sk.joint(j).offset[k]);
    std::vector<std::string> c;
    for (const bvh::Channel ch : sk.channels(j)) c.emplace_back(bvh::channel_name(ch));
    channels.push_back(std::move(c));
    if (sk.joint(j).end_site)
      end_sites.append(py::make_tuple((*sk.joint(j).end_site)[0], (*sk.joint(j).end_site)[1], (*sk.joint(j).end_site)[2]));
    else
      end_sites.append(py::none());
  }
  py::dict d;
  d["names"] = names;
  d["parents"] = array<std::int64_t>(parents, {J});
  d["offsets"] = array<double>(offsets, {J, 3});
  d["channels"] = channels;
  d["end_sites"] = end_sites;
  d["root_joint"] = dataset::root_joint_of(sk);
  return d;
}

class PyCorpus {
 public:
  explicit PyCorpus(const std::string& path) : corpus_(take(corpus::Corpus::open(path, corpus::OpenMode::read_only))) {}

  std::string path() const { return corpus_.path(); }
  std::string neutral_style() const {
    return take(corpus_.neutral_style()).value_or(std::string(corpus::kDefaultNeutralStyle));
  }
  py::list clips() const {
    py::list out;
    for (const corpus::ClipRecord& r : take(corpus_.list_clips())) out.append(record_dict(r));
    return out;
  }
  py::dict skeleton(std::int64_t id) const {
    const corpus::ClipRecord r = take(corpus_.clip(id));
    return skeleton_dict(*take(corpus_.load_skeleton(r.skeleton_id)));
  }
  py::object provenance(std::int64_t id) const {
    const auto doc = take(corpus_.provenance(id));
    if (!doc) return py::none();
    return py::str(doc->dump());
  }
  // Labels plus the arrays: channels (F × C, the stored BVH values), rotations,
  // translations, root_position and contacts as the npz export writes them.
  py::dict clip(std::int64_t id) const {
    const corpus::ClipRecord r = take(corpus_.clip(id));
    const motion::Animation anim = take(corpus_.load_animation(id));
    const transfer::FootSettings feet = transfer::TransferSettings{}.feet;
    const auto legs = take(transfer::find_legs(*anim.skeleton, feet));
    const std::string where = corpus_.path() + " clip " + std::to_string(id);
    const dataset::ClipArrays a = take(dataset::clip_arrays(anim, dataset::root_joint_of(*anim.skeleton), legs, feet, where));
    const py::ssize_t F = anim.frame_count, J = anim.skeleton->joint_count(), C = anim.skeleton->channel_count();
    std::vector<double> frames(static_cast<std::size_t>(F * C));
    for (py::ssize_t c = 0; c < C; ++c)
      for (py::ssize_t f = 0; f < F; ++f) frames[f * C + c] = anim.at(static_cast<int>(c), static_cast<int>(f));
    py::dict d = record_dict(r);
    d["channels"] = array<double>(frames, {F, C});
    d["rotations"] = array<double>(a.rotations, {F, J, 4});
    d["translations"] = array<double>(a.translations, {F, J, 3});
    d["root_position"] = array<double>(a.root, {F, 3});
    d["contacts"] = array<bool>(a.contacts, {F, static_cast<py::ssize_t>(legs.size())});
    return d;
  }

 private:
  corpus::Corpus corpus_;
};

}  // namespace

PYBIND11_MODULE(stylefill, m) {
  m.doc() = "Read a stylefill corpus (SQLite) read-only; clips as NumPy arrays (docs/FORMATS.md, the npz export)";
  m.attr("__version__") = kVersion;
  m.attr("commit") = kGitCommit;
  py::register_exception<CorpusError>(m, "Error", PyExc_RuntimeError);
  py::class_<PyCorpus>(m, "Corpus", "A corpus file opened read-only")
      .def(py::init<const std::string&>(), py::arg("path"))
      .def_property_readonly("path", &PyCorpus::path)
      .def_property_readonly("neutral_style", &PyCorpus::neutral_style)
      .def("clips", &PyCorpus::clips, "Every clip's labels, origin, timing and hashes, in id order")
      .def("clip", &PyCorpus::clip, py::arg("id"),
           "One clip: labels plus channels, rotations (w, x, y, z), translations, root_position, contacts")
      .def("skeleton", &PyCorpus::skeleton, py::arg("id"), "The clip's skeleton: names, parents, offsets, channels")
      .def("provenance", &PyCorpus::provenance, py::arg("id"), "A generated clip's provenance JSON text, else None");
}
