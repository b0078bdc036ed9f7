#include "orchard_semantic/trainer.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

namespace orchard_semantic {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

[[noreturn]] void csvFail(const std::string& path, std::size_t line, const std::string& column,
                          const std::string& value, const std::string& reason) {
  std::ostringstream os;
  os << path << ":" << line << ": " << column;
  if (!column.empty()) os << " = '" << value << "'";
  os << ": " << reason;
  throw std::runtime_error(os.str());
}

double parseNumber(const std::string& path, std::size_t line, const std::string& column,
                   const std::string& text, bool allow_nan) {
  if (allow_nan && (text == "nan" || text == "NaN" || text == "NAN")) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    csvFail(path, line, column, text, "not a number");
  }
  if (used != text.size() || !std::isfinite(v)) {
    csvFail(path, line, column, text,
            allow_nan ? "not a number (write nan for a missing value)" : "not a finite number");
  }
  return v;
}

int parseLabel(const std::string& path, std::size_t line, const std::string& column,
               const std::string& text, bool allow_empty) {
  if (text.empty()) {
    if (allow_empty) return 0;
    csvFail(path, line, column, text, "a label is required");
  }
  if (const int z = stateFromName(text)) return z;
  if (text.size() == 1 && text[0] >= '1' && text[0] <= '5') return text[0] - '0';
  csvFail(path, line, column, text,
          "unknown semantic state (open_field, headland, dense_trees, sparse_trees, end_of_row "
          "or 1..5)");
}

// Reads non-empty, non-comment lines; returns (line number, cells).
std::vector<std::pair<std::size_t, std::vector<std::string>>> readCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the file");
  std::vector<std::pair<std::size_t, std::vector<std::string>>> rows;
  std::string line;
  std::size_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    rows.emplace_back(n, splitCsv(t));
  }
  if (rows.empty()) throw std::runtime_error(path + ": no header line");
  return rows;
}

void checkHeader(const std::string& path, std::size_t line, const std::vector<std::string>& h,
                 std::size_t index, const std::string& expected) {
  if (index >= h.size() || h[index] != expected) {
    csvFail(path, line, "header column " + std::to_string(index + 1),
            index < h.size() ? h[index] : "", "expected '" + expected + "'");
  }
}

struct Sequencer {  // sequence breaks: time going back or a gap longer than max_gap
  double max_gap;
  bool continues(const Sample& a, const Sample& b) const {
    return b.t >= a.t && b.t - a.t <= max_gap;
  }
};

std::string number(double x) {
  std::ostringstream os;
  os << x;
  return os.str();
}

std::vector<double> frameOf(const Sample& s, const std::vector<std::size_t>& idx) {
  std::vector<double> f(idx.size());
  for (std::size_t i = 0; i < idx.size(); ++i) f[i] = s.features[idx[i]];
  return f;
}
}  // namespace

std::size_t SampleSet::labelled() const {
  return static_cast<std::size_t>(
      std::count_if(samples.begin(), samples.end(), [](const Sample& s) { return s.label > 0; }));
}

SampleSet readSamplesCsv(const std::string& path) {
  const auto rows = readCsv(path);
  const auto& [hline, h] = rows.front();
  if (h.size() < 5) {
    csvFail(path, hline, "header", "", "expected t,label,<feature names...>,speed,yaw_rate");
  }
  checkHeader(path, hline, h, 0, "t");
  checkHeader(path, hline, h, 1, "label");
  checkHeader(path, hline, h, h.size() - 2, "speed");
  checkHeader(path, hline, h, h.size() - 1, "yaw_rate");
  SampleSet set;
  std::set<std::string> names;
  for (std::size_t i = 2; i + 2 < h.size(); ++i) {
    if (h[i].empty() || !names.insert(h[i]).second) {
      csvFail(path, hline, "header column " + std::to_string(i + 1), h[i],
              "empty or duplicate feature name");
    }
    set.features.push_back(h[i]);
  }
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& [line, c] = rows[r];
    if (c.size() != h.size()) {
      csvFail(path, line, "line", std::to_string(c.size()) + " columns",
              "expected " + std::to_string(h.size()) + " columns as in the header");
    }
    Sample s;
    s.t = parseNumber(path, line, "t", c[0], false);
    s.label = parseLabel(path, line, "label", c[1], true);
    for (std::size_t i = 2; i + 2 < c.size(); ++i) {
      s.features.push_back(parseNumber(path, line, h[i], c[i], true));
    }
    s.speed = parseNumber(path, line, "speed", c[c.size() - 2], true);
    s.yaw_rate = parseNumber(path, line, "yaw_rate", c[c.size() - 1], true);
    set.samples.push_back(std::move(s));
  }
  return set;
}

std::vector<LabelInterval> readIntervalsCsv(const std::string& path) {
  const auto rows = readCsv(path);
  const auto& [hline, h] = rows.front();
  if (h.size() != 3) csvFail(path, hline, "header", "", "expected start,end,label");
  checkHeader(path, hline, h, 0, "start");
  checkHeader(path, hline, h, 1, "end");
  checkHeader(path, hline, h, 2, "label");
  std::vector<std::pair<LabelInterval, std::size_t>> out;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& [line, c] = rows[r];
    if (c.size() != 3) {
      csvFail(path, line, "line", std::to_string(c.size()) + " columns", "expected 3 columns");
    }
    LabelInterval iv;
    iv.start = parseNumber(path, line, "start", c[0], false);
    iv.end = parseNumber(path, line, "end", c[1], false);
    iv.label = parseLabel(path, line, "label", c[2], false);
    if (!(iv.end > iv.start)) csvFail(path, line, "end", c[1], "must be greater than start");
    out.emplace_back(iv, line);
  }
  std::sort(out.begin(), out.end(),
            [](const auto& a, const auto& b) { return a.first.start < b.first.start; });
  std::vector<LabelInterval> ivs;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (i > 0 && out[i].first.start < out[i - 1].first.end) {
      csvFail(path, out[i].second, "start", number(out[i].first.start),
              "overlaps the interval of line " + std::to_string(out[i - 1].second));
    }
    ivs.push_back(out[i].first);
  }
  return ivs;
}

std::size_t applyLabels(SampleSet& set, const std::vector<LabelInterval>& intervals) {
  std::vector<LabelInterval> iv = intervals;
  std::sort(iv.begin(), iv.end(),
            [](const LabelInterval& a, const LabelInterval& b) { return a.start < b.start; });
  std::size_t n = 0;
  for (auto& s : set.samples) {
    s.label = 0;
    auto it = std::upper_bound(iv.begin(), iv.end(), s.t,
                               [](double t, const LabelInterval& i) { return t < i.start; });
    if (it != iv.begin() && s.t < std::prev(it)->end) {
      s.label = std::prev(it)->label;
      ++n;
    }
  }
  return n;
}

SemanticModel train(const SampleSet& set, const TrainerOptions& o, const ProgressCallback& progress,
                    TrainingReport* report) {
  if (!(o.transition_alpha > 0.0) || !(o.output_alpha > 0.0) || !(o.max_gap > 0.0)) {
    throw std::invalid_argument("train: smoothing constants and max_gap must be > 0");
  }
  if (set.features.empty()) throw std::invalid_argument("train: no feature");
  for (const auto& [name, levels] : o.feature_max_levels) {
    if (std::find(set.features.begin(), set.features.end(), name) == set.features.end())
      throw std::invalid_argument("train: feature_max_levels names '" + name +
                                  "', which is not a feature of the samples");
    if (levels < 1)
      throw std::invalid_argument("train: feature_max_levels " + name + " = " +
                                  std::to_string(levels) + ": must be >= 1");
  }
  for (std::size_t k = 0; k < set.samples.size(); ++k) {
    const Sample& s = set.samples[k];
    if (s.features.size() != set.features.size()) {
      throw std::invalid_argument("train: sample " + std::to_string(k) + " has " +
                                  std::to_string(s.features.size()) + " features, expected " +
                                  std::to_string(set.features.size()));
    }
    if (s.label < 0 || s.label > kNumStates) {
      throw std::invalid_argument("train: sample " + std::to_string(k) + " has label " +
                                  std::to_string(s.label));
    }
  }
  const std::size_t labelled = set.labelled();
  if (labelled == 0) throw std::invalid_argument("train: no labelled sample");
  auto tell = [&](const std::string& stage, double f) {
    if (progress) progress(stage, f);
  };
  const double steps = static_cast<double>(set.features.size()) + 2.0;

  // 1. Quantisers.
  TrainingReport rep;
  rep.labelled = labelled;
  std::vector<FeatureQuantiser> fq;
  std::map<std::string, std::string> prov;
  for (std::size_t i = 0; i < set.features.size(); ++i) {
    tell("quantiser " + set.features[i], static_cast<double>(i) / steps);
    std::vector<std::vector<double>> per_class(kNumStates);
    for (const auto& s : set.samples) {
      if (s.label > 0) per_class[static_cast<std::size_t>(s.label - 1)].push_back(s.features[i]);
    }
    QuantiserDesign d;
    QuantiserOptions qo = o.quantiser;
    if (const auto it = o.feature_max_levels.find(set.features[i]);
        it != o.feature_max_levels.end())
      qo.max_levels = it->second;
    fq.push_back({set.features[i], Quantiser::design(per_class, qo, &d)});
    prov["training_error_" + set.features[i]] = number(d.training_error);
    rep.quantisers.push_back(d);
  }
  std::vector<int> radices;
  for (const auto& f : fq) radices.push_back(f.quantiser.levels());
  const OutputAlphabet alphabet(radices);

  // 2. Symbols and counts.
  tell("counts", (steps - 2.0) / steps);
  const int nv = o.motion.inputs();
  const std::size_t nz = kNumStates;
  std::vector<int> w(set.samples.size()), v(set.samples.size());
  std::set<int> seen;
  std::vector<double> n_z(nz, 0.0);
  std::map<int, std::vector<double>> n_zw;  // w -> per z
  for (std::size_t k = 0; k < set.samples.size(); ++k) {
    const Sample& s = set.samples[k];
    std::vector<int> lv(fq.size());
    for (std::size_t i = 0; i < fq.size(); ++i) lv[i] = fq[i].quantiser.quantise(s.features[i]);
    w[k] = alphabet.combine(lv);
    v[k] = o.motion.quantise(s.speed, s.yaw_rate);
    if (s.label == 0) continue;
    const std::size_t z = static_cast<std::size_t>(s.label - 1);
    n_z[z] += 1.0;
    if (w[k] >= 0) {
      seen.insert(w[k]);
      auto& row = n_zw[w[k]];
      row.resize(nz, 0.0);
      row[z] += 1.0;
    }
  }
  if (seen.empty()) throw std::invalid_argument("train: every labelled frame has a NaN feature");
  const Sequencer seq{o.max_gap};
  const std::size_t nrow = nz * static_cast<std::size_t>(nv);
  std::vector<std::vector<double>> n_zvz(nrow, std::vector<double>(nz, 0.0));
  std::map<std::tuple<std::size_t, int, int>, double> n_joint;  // (row, z', w)
  std::vector<double> n_zv_joint(nrow, 0.0);
  for (std::size_t k = 0; k + 1 < set.samples.size(); ++k) {
    const Sample& a = set.samples[k];
    const Sample& b = set.samples[k + 1];
    if (a.label == 0 || b.label == 0 || !seq.continues(a, b)) continue;
    const std::size_t r = static_cast<std::size_t>(a.label - 1) * static_cast<std::size_t>(nv) +
                          static_cast<std::size_t>(v[k]);
    n_zvz[r][static_cast<std::size_t>(b.label - 1)] += 1.0;
    ++rep.transitions;
    if (w[k] >= 0) {
      n_joint[{r, b.label, w[k]}] += 1.0;
      n_zv_joint[r] += 1.0;
    }
  }
  rep.seen_symbols = seen.size();

  // 3. L.
  tell("behaviour relation", (steps - 1.0) / steps);
  const double aT = o.transition_alpha, aO = o.output_alpha;
  const double nw_seen = static_cast<double>(seen.size());
  std::vector<BehaviourEntry> entries;
  for (int z = 1; z <= kNumStates; ++z) {
    const std::size_t zi = static_cast<std::size_t>(z - 1);
    // Pooled over the inputs: T0(z' | z) = (n(z, ., z') + a_T) / (n(z, .) + 5 a_T), the prior
    // mean of the per-input estimate (an input never seen in z keeps T0, not a uniform jump).
    std::vector<double> pooled(nz, 0.0);
    double n_pooled = 0.0;
    for (int vv = 0; vv < nv; ++vv) {
      for (std::size_t j = 0; j < nz; ++j) {
        pooled[j] += n_zvz[zi * static_cast<std::size_t>(nv) + static_cast<std::size_t>(vv)][j];
      }
    }
    for (double c : pooled) n_pooled += c;
    for (double& c : pooled) c = (c + aT) / (n_pooled + nz * aT);
    for (int vv = 0; vv < nv; ++vv) {
      const std::size_t r = zi * static_cast<std::size_t>(nv) + static_cast<std::size_t>(vv);
      double n_row = 0.0;
      for (double c : n_zvz[r]) n_row += c;
      for (int zn = 1; zn <= kNumStates; ++zn) {
        const std::size_t j = static_cast<std::size_t>(zn - 1);
        const double t = (n_zvz[r][j] + nz * aT * pooled[j]) / (n_row + nz * aT);
        for (int ww : seen) {
          double p;
          if (o.estimator == LEstimator::kFactorised) {
            const double ow = (n_zw[ww][zi] + aO) / (n_z[zi] + nw_seen * aO);
            p = t * ow;
          } else {
            const auto it = n_joint.find({r, zn, ww});
            const double c = it == n_joint.end() ? 0.0 : it->second;
            p = (c + aO) / (n_zv_joint[r] + static_cast<double>(nz) * nw_seen * aO);
          }
          entries.push_back({z, vv, zn, ww, p});
        }
      }
    }
  }
  std::vector<double> initial(nz);
  for (std::size_t z = 0; z < nz; ++z) {
    initial[z] = (n_z[z] + aT) / (static_cast<double>(labelled) + nz * aT);
  }
  prov["trainer"] = "orchard_semantic::train (KDE/Bayes quantisers, Lidstone-smoothed counts)";
  prov["source"] = o.source.empty() ? std::string("unspecified") : o.source;
  prov["samples"] = std::to_string(set.samples.size());
  prov["labelled"] = std::to_string(labelled);
  prov["transitions"] = std::to_string(rep.transitions);
  prov["seen_symbols"] = std::to_string(seen.size());
  prov["alphabet_size"] = std::to_string(alphabet.size());
  prov["estimator"] =
      o.estimator == LEstimator::kFactorised ? "factorised T(z'|z,v) O(w|z)" : "joint n(z,v,z',w)";
  prov["transition_alpha"] = number(aT);
  prov["output_alpha"] = number(aO);
  prov["max_gap"] = number(o.max_gap);
  prov["quantiser"] = "Gaussian KDE (Silverman), Bayes boundaries on " +
                      std::to_string(o.quantiser.grid_points) + " grid points, max_levels " +
                      std::to_string(o.quantiser.max_levels) + ", min level fraction " +
                      number(o.quantiser.min_level_fraction) + ", min level samples " +
                      std::to_string(o.quantiser.min_level_samples);
  for (const auto& [name, levels] : o.feature_max_levels)
    prov["max_levels_" + name] = std::to_string(levels);
  for (int z = 1; z <= kNumStates; ++z) {
    prov["samples_" + stateNames()[static_cast<std::size_t>(z - 1)]] =
        std::to_string(static_cast<long>(n_z[static_cast<std::size_t>(z - 1)]));
  }
  SemanticModel model(fq, o.motion, Automaton(nv, alphabet.size(), entries, initial), prov);
  tell("done", 1.0);
  if (report) *report = rep;
  return model;
}

std::vector<std::string> trainingHeader(const SemanticModel& model) {
  const auto& p = model.provenance();
  auto get = [&](const std::string& k) {
    const auto it = p.find(k);
    return it == p.end() ? std::string("?") : it->second;
  };
  std::vector<std::string> h;
  h.push_back("Trained by " + get("trainer"));
  h.push_back("from " + get("source") + ": " + get("labelled") + " labelled of " + get("samples") +
              " samples, " + get("transitions") + " transitions");
  h.push_back("L estimator: " + get("estimator") + ", Lidstone a_T = " + get("transition_alpha") +
              ", a_O = " + get("output_alpha"));
  h.push_back("quantisers: " + get("quantiser"));
  h.push_back("output symbols seen in training: " + get("seen_symbols") + " of " +
              get("alphabet_size") + " (others are uninformative for the observer)");
  return h;
}

void saveTrainedModel(const SemanticModel& model, const std::string& path) {
  model.saveFile(path, trainingHeader(model));
}

std::vector<int> classifySequence(const SemanticModel& model, const SampleSet& set,
                                  ObserverOptions options, double max_gap) {
  const std::vector<std::size_t> idx = model.featureIndices(set.features);
  Observer obs(model.automaton(), options);
  const Sequencer seq{max_gap};
  std::vector<int> out;
  out.reserve(set.samples.size());
  for (std::size_t k = 0; k < set.samples.size(); ++k) {
    const Sample& s = set.samples[k];
    if (k > 0 && !seq.continues(set.samples[k - 1], s)) obs.reset();
    obs.step(model.inputSymbol(s.speed, s.yaw_rate), model.outputSymbol(frameOf(s, idx)));
    out.push_back(obs.mostProbableFiltered());
  }
  return out;
}

FrameClassifier::FrameClassifier(const SemanticModel& model, const SampleSet& training,
                                 double alpha)
    : model_(&model) {
  if (!(alpha > 0.0)) throw std::invalid_argument("FrameClassifier: alpha must be > 0");
  const std::vector<std::size_t> idx = model.featureIndices(training.features);
  std::vector<double> n_z(kNumStates, 0.0);
  std::map<int, std::vector<double>> n;
  for (const auto& s : training.samples) {
    if (s.label == 0) continue;
    n_z[static_cast<std::size_t>(s.label - 1)] += 1.0;
    const int w = model.outputSymbol(frameOf(s, idx));
    if (w < 0) continue;
    auto& row = n[w];
    row.resize(kNumStates, 0.0);
    row[static_cast<std::size_t>(s.label - 1)] += 1.0;
  }
  double total = 0.0;
  for (double c : n_z) total += c;
  if (total == 0.0) throw std::invalid_argument("FrameClassifier: no labelled sample");
  const double nw = static_cast<double>(n.size());
  log_prior_.resize(kNumStates);
  for (std::size_t z = 0; z < kNumStates; ++z) {
    log_prior_[z] = std::log((n_z[z] + alpha) / (total + kNumStates * alpha));
  }
  for (const auto& kv : n) {
    std::vector<double> lo(kNumStates);
    for (std::size_t z = 0; z < kNumStates; ++z) {
      lo[z] = std::log((kv.second[z] + alpha) / (n_z[z] + nw * alpha));
    }
    log_o_[kv.first] = lo;
  }
}

int FrameClassifier::classify(const std::vector<double>& frame) const {
  const int w = model_->outputSymbol(frame);
  const auto it = log_o_.find(w);
  std::vector<double> score = log_prior_;
  if (it != log_o_.end()) {
    for (std::size_t z = 0; z < score.size(); ++z) score[z] += it->second[z];
  }
  return static_cast<int>(std::max_element(score.begin(), score.end()) - score.begin()) + 1;
}

std::vector<int> FrameClassifier::classify(const SampleSet& set) const {
  const std::vector<std::size_t> idx = model_->featureIndices(set.features);
  std::vector<int> out;
  for (const auto& s : set.samples) out.push_back(classify(frameOf(s, idx)));
  return out;
}

KdeNaiveBayes::KdeNaiveBayes(const SampleSet& training, std::size_t max_kde_samples)
    : features_(training.features) {
  const std::size_t nf = features_.size();
  std::vector<std::vector<std::vector<double>>> x(kNumStates, std::vector<std::vector<double>>(nf));
  std::vector<double> n_z(kNumStates, 0.0), lo(nf, std::numeric_limits<double>::infinity()),
      hi(nf, -std::numeric_limits<double>::infinity());
  for (const auto& s : training.samples) {
    if (s.label == 0) continue;
    n_z[static_cast<std::size_t>(s.label - 1)] += 1.0;
    for (std::size_t i = 0; i < nf; ++i) {
      if (!std::isfinite(s.features[i])) continue;
      x[static_cast<std::size_t>(s.label - 1)][i].push_back(s.features[i]);
      lo[i] = std::min(lo[i], s.features[i]);
      hi[i] = std::max(hi[i], s.features[i]);
    }
  }
  double total = 0.0;
  for (double c : n_z) total += c;
  if (total == 0.0) throw std::invalid_argument("KdeNaiveBayes: no labelled sample");
  log_prior_.resize(kNumStates);
  kde_.resize(kNumStates);
  for (std::size_t z = 0; z < kNumStates; ++z) {
    log_prior_[z] = n_z[z] > 0.0 ? std::log(n_z[z] / total) : kNegInf;
    kde_[z].resize(nf);
    for (std::size_t i = 0; i < nf; ++i) {
      if (x[z][i].empty()) continue;
      // Same fallback as the quantiser design: 1 % of the feature's spread.
      const double spread = hi[i] > lo[i] ? hi[i] - lo[i] : std::max(1.0, std::abs(lo[i]));
      kde_[z][i] =
          Kde(thinEvenly(x[z][i], max_kde_samples), silvermanBandwidth(x[z][i]), 0.01 * spread);
    }
  }
}

int KdeNaiveBayes::classify(const std::vector<double>& frame) const {
  if (frame.size() != features_.size()) {
    throw std::invalid_argument("KdeNaiveBayes: frame has " + std::to_string(frame.size()) +
                                " values, expected " + std::to_string(features_.size()));
  }
  std::vector<double> score = log_prior_;
  for (std::size_t z = 0; z < score.size(); ++z) {
    if (score[z] == kNegInf) continue;
    for (std::size_t i = 0; i < frame.size(); ++i) {
      if (std::isfinite(frame[i]) && kde_[z][i].size() > 0)
        score[z] += kde_[z][i].logDensity(frame[i]);
    }
  }
  return static_cast<int>(std::max_element(score.begin(), score.end()) - score.begin()) + 1;
}

std::vector<int> KdeNaiveBayes::classify(const SampleSet& set) const {
  std::vector<std::size_t> idx;
  for (const auto& f : features_) {
    const auto it = std::find(set.features.begin(), set.features.end(), f);
    if (it == set.features.end()) {
      throw std::invalid_argument("KdeNaiveBayes: the samples lack feature '" + f + "'");
    }
    idx.push_back(static_cast<std::size_t>(it - set.features.begin()));
  }
  std::vector<int> out;
  for (const auto& s : set.samples) out.push_back(classify(frameOf(s, idx)));
  return out;
}

double accuracy(const std::vector<int>& predicted, const SampleSet& set) {
  if (predicted.size() != set.samples.size()) {
    throw std::invalid_argument("accuracy: sizes differ");
  }
  std::size_t n = 0, ok = 0;
  for (std::size_t k = 0; k < predicted.size(); ++k) {
    if (set.samples[k].label == 0) continue;
    ++n;
    if (predicted[k] == set.samples[k].label) ++ok;
  }
  return n == 0 ? 0.0 : static_cast<double>(ok) / static_cast<double>(n);
}

}  // namespace orchard_semantic
