#include "fungraph/eval/coco_eval.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numeric>
#include <set>

#include "fungraph/core/error.h"

namespace fungraph::eval {
namespace {

constexpr int kT = 10, kR = 101, kA = 4, kM = 3;
constexpr int kMaxDets[kM] = {1, 10, 100};
constexpr double kAreaLo[kA] = {0.0, 0.0, 32.0 * 32.0, 96.0 * 96.0};
constexpr double kAreaHi[kA] = {1e10, 32.0 * 32.0, 96.0 * 96.0, 1e10};

struct Gt {
  int64_t id;
  double box[4];
  double area;
  bool crowd;
};
struct Dt {
  int64_t id;  // 1-based position in the results, as loadRes numbers them
  double box[4];
  double area;
  double score;
};

// One (image, category, area range) evaluation at maxDets[-1].
struct ImageEval {
  bool valid = false;
  std::vector<double> scores;                    // detections sorted by score (truncated)
  std::vector<std::vector<int64_t>> dt_matches;  // [t][d] matched gt id, 0 = none
  std::vector<std::vector<uint8_t>> dt_ignore;   // [t][d]
  std::vector<uint8_t> gt_ignore;                // per gt (sorted)
};

double BoxIou(const double d[4], const double g[4], bool crowd) {
  const double w = std::min(d[0] + d[2], g[0] + g[2]) - std::max(d[0], g[0]);
  if (w <= 0) return 0;
  const double h = std::min(d[1] + d[3], g[1] + g[3]) - std::max(d[1], g[1]);
  if (h <= 0) return 0;
  const double i = w * h;
  const double da = d[2] * d[3];
  const double u = crowd ? da : da + g[2] * g[3] - i;
  return i / u;
}

std::vector<size_t> StableOrder(size_t n, const std::function<bool(size_t, size_t)>& less) {
  std::vector<size_t> o(n);
  std::iota(o.begin(), o.end(), size_t{0});
  std::stable_sort(o.begin(), o.end(), less);
  return o;
}

ImageEval EvaluateImage(const std::vector<Gt>& gts_in, const std::vector<Dt>& dts_sorted,
                        const std::vector<std::vector<double>>& ious_full, int area_idx,
                        const double* thresholds) {
  ImageEval e;
  if (gts_in.empty() && dts_sorted.empty()) return e;
  e.valid = true;
  const double lo = kAreaLo[area_idx], hi = kAreaHi[area_idx];
  std::vector<uint8_t> ig(gts_in.size());
  for (size_t g = 0; g < gts_in.size(); ++g)
    ig[g] = gts_in[g].crowd || gts_in[g].area < lo || gts_in[g].area > hi;
  const auto gorder = StableOrder(gts_in.size(), [&](size_t a, size_t b) { return ig[a] < ig[b]; });
  const size_t nd = std::min(dts_sorted.size(), static_cast<size_t>(kMaxDets[kM - 1]));
  const size_t ng = gts_in.size();
  e.gt_ignore.resize(ng);
  for (size_t g = 0; g < ng; ++g) e.gt_ignore[g] = ig[gorder[g]];
  e.scores.resize(nd);
  for (size_t d = 0; d < nd; ++d) e.scores[d] = dts_sorted[d].score;
  e.dt_matches.assign(kT, std::vector<int64_t>(nd, 0));
  e.dt_ignore.assign(kT, std::vector<uint8_t>(nd, 0));
  for (int t = 0; t < kT; ++t) {
    std::vector<int64_t> gtm(ng, 0);
    if (ng > 0) {
      for (size_t d = 0; d < nd; ++d) {
        double iou = std::min(thresholds[t], 1 - 1e-10);
        long m = -1;
        for (size_t g = 0; g < ng; ++g) {
          const Gt& gt = gts_in[gorder[g]];
          if (gtm[g] > 0 && !gt.crowd) continue;
          if (m > -1 && e.gt_ignore[m] == 0 && e.gt_ignore[g] == 1) break;
          const double v = ious_full[d][gorder[g]];
          if (v < iou) continue;
          iou = v;
          m = static_cast<long>(g);
        }
        if (m == -1) continue;
        e.dt_ignore[t][d] = e.gt_ignore[m];
        e.dt_matches[t][d] = gts_in[gorder[m]].id;
        gtm[m] = dts_sorted[d].id;
      }
    }
    for (size_t d = 0; d < nd; ++d) {
      const bool outside = dts_sorted[d].area < lo || dts_sorted[d].area > hi;
      if (e.dt_matches[t][d] == 0 && outside) e.dt_ignore[t][d] = 1;
    }
  }
  return e;
}

double MeanValid(const std::vector<double>& v) {
  double s = 0;
  size_t n = 0;
  for (double x : v)
    if (x > -1) {
      s += x;
      ++n;
    }
  return n ? s / static_cast<double>(n) : -1;
}

using ImageCategory = std::pair<int64_t, int64_t>;  // (image id, category id)

// COCOeval._prepare: GT and detections grouped by (image, category), with the ids evaluated.
struct CocoInputs {
  std::vector<int64_t> img_ids, cat_ids;  // increasing
  std::map<int64_t, std::string> cat_names;
  std::map<ImageCategory, std::vector<Gt>> gts;
  std::map<ImageCategory, std::vector<Dt>> dts;
};

CocoInputs Prepare(const io::CocoDataset& gt, const std::vector<io::CocoResult>& dt,
                   const std::string& results_source, CocoEvalResult& res) {
  CocoInputs in;
  std::set<int64_t> img_set;
  for (const auto& im : gt.images) img_set.insert(im.id);
  in.img_ids.assign(img_set.begin(), img_set.end());
  for (const auto& c : gt.categories) in.cat_names[c.id] = c.name;
  for (const auto& [id, name] : in.cat_names) in.cat_ids.push_back(id);
  res.num_images = in.img_ids.size();
  for (const auto& a : gt.annotations) {
    if (!in.cat_names.count(a.category_id) || !img_set.count(a.image_id)) continue;
    in.gts[{a.image_id, a.category_id}].push_back(
        Gt{a.id, {a.bbox[0], a.bbox[1], a.bbox[2], a.bbox[3]}, a.area, a.iscrowd != 0});
    ++res.num_gt;
  }
  for (size_t i = 0; i < dt.size(); ++i) {
    const auto& d = dt[i];
    const std::string where = results_source + " detection " + std::to_string(i);
    if (!img_set.count(d.image_id))
      ThrowBadInput(where, "detection names an image id that is not in the GT dataset",
                    std::to_string(d.image_id));
    if (!std::isfinite(d.score) || !std::isfinite(d.bbox[0]) || !std::isfinite(d.bbox[1]) ||
        !std::isfinite(d.bbox[2]) || !std::isfinite(d.bbox[3]))
      ThrowBadInput(where, "detection score and bbox must be finite numbers");
    ++res.num_detections;
    if (!in.cat_names.count(d.category_id)) {
      ++res.num_detections_unknown_category;
      continue;
    }
    in.dts[{d.image_id, d.category_id}].push_back(Dt{static_cast<int64_t>(i) + 1,
                                                     {d.bbox[0], d.bbox[1], d.bbox[2], d.bbox[3]},
                                                     d.bbox[2] * d.bbox[3],
                                                     d.score});
  }
  return in;
}

// COCOeval.params: IoU thresholds np.linspace(.5, .95, 10) and recall points
// np.linspace(0, 1, 101), computed as numpy does.
struct CocoParams {
  double iou_thresholds[kT];
  double recall_thresholds[kR];
  CocoParams() {
    const double step = (0.95 - 0.5) / 9;
    for (int t = 0; t < kT - 1; ++t) iou_thresholds[t] = t * step + 0.5;
    iou_thresholds[kT - 1] = 0.95;
    for (int r = 0; r < kR; ++r) recall_thresholds[r] = r * 0.01;
  }
};

// COCOeval.eval's precision[t][r][k][a][m] and recall[t][k][a][m]; -1 = no GT.
class CocoTables {
 public:
  explicit CocoTables(size_t num_categories)
      : K_(num_categories),
        precision_(kT * kR * K_ * kA * kM, -1.0),
        recall_(kT * K_ * kA * kM, -1.0) {}
  size_t num_categories() const { return K_; }
  double& P(int t, int r, size_t k, int a, int m) {
    return precision_[(((t * kR + r) * K_ + k) * kA + a) * kM + m];
  }
  double& R(int t, size_t k, int a, int m) { return recall_[((t * K_ + k) * kA + a) * kM + m]; }

 private:
  size_t K_;
  std::vector<double> precision_, recall_;
};

// COCOeval.evaluate for one category: per area range, one ImageEval per image (computeIoU on
// the detections sorted by score, stable, truncated to maxDets[-1], then evaluateImg).
std::vector<std::vector<ImageEval>> EvaluateCategory(const CocoInputs& in, int64_t cat_id,
                                                     const CocoParams& params) {
  static const std::vector<Gt> kNoGt;
  static const std::vector<Dt> kNoDt;
  const size_t I = in.img_ids.size();
  std::vector<std::vector<Dt>> sorted_dts(I);
  std::vector<std::vector<std::vector<double>>> ious(I);
  std::vector<const std::vector<Gt>*> img_gts(I);
  for (size_t i = 0; i < I; ++i) {
    const auto gi = in.gts.find({in.img_ids[i], cat_id});
    const auto di = in.dts.find({in.img_ids[i], cat_id});
    img_gts[i] = gi == in.gts.end() ? &kNoGt : &gi->second;
    const auto& raw = di == in.dts.end() ? kNoDt : di->second;
    const auto order =
        StableOrder(raw.size(), [&](size_t a, size_t b) { return raw[a].score > raw[b].score; });
    for (size_t j = 0; j < std::min(order.size(), static_cast<size_t>(kMaxDets[kM - 1])); ++j)
      sorted_dts[i].push_back(raw[order[j]]);
    ious[i].assign(sorted_dts[i].size(), std::vector<double>(img_gts[i]->size(), 0));
    for (size_t d = 0; d < sorted_dts[i].size(); ++d)
      for (size_t g = 0; g < img_gts[i]->size(); ++g)
        ious[i][d][g] = BoxIou(sorted_dts[i][d].box, (*img_gts[i])[g].box, (*img_gts[i])[g].crowd);
  }
  std::vector<std::vector<ImageEval>> evals(kA, std::vector<ImageEval>(I));
  for (int a = 0; a < kA; ++a)
    for (size_t i = 0; i < I; ++i)
      evals[static_cast<size_t>(a)][i] =
          EvaluateImage(*img_gts[i], sorted_dts[i], ious[i], a, params.iou_thresholds);
  return evals;
}

// COCOeval.accumulate for one (category, area range, maxDets): the detections of all images
// sorted by score, cumulative TP/FP per IoU threshold, recall and the precision envelope sampled
// at the recall points.
void Accumulate(const std::vector<ImageEval>& evals, size_t k, int a, int m,
                const CocoParams& params, CocoTables& tables) {
  const size_t max_det = kMaxDets[m];
  std::vector<double> scores;
  std::vector<std::pair<size_t, size_t>> where;  // (image, det)
  size_t npig = 0;
  bool any = false;
  for (size_t i = 0; i < evals.size(); ++i) {
    const auto& e = evals[i];
    if (!e.valid) continue;
    any = true;
    for (size_t d = 0; d < std::min(max_det, e.scores.size()); ++d) {
      scores.push_back(e.scores[d]);
      where.emplace_back(i, d);
    }
    for (uint8_t g : e.gt_ignore) npig += g == 0;
  }
  if (!any || npig == 0) return;
  const auto order =
      StableOrder(scores.size(), [&](size_t x, size_t y) { return scores[x] > scores[y]; });
  const size_t nd = order.size();
  for (int t = 0; t < kT; ++t) {
    std::vector<double> rc(nd), pr(nd);
    double tps = 0, fps = 0;
    for (size_t j = 0; j < nd; ++j) {
      const auto [i, d] = where[order[j]];
      const bool matched = evals[i].dt_matches[t][d] != 0;
      const bool ignored = evals[i].dt_ignore[t][d] != 0;
      tps += (matched && !ignored) ? 1.0 : 0.0;
      fps += (!matched && !ignored) ? 1.0 : 0.0;
      rc[j] = tps / static_cast<double>(npig);
      pr[j] = tps / (fps + tps + 2.220446049250313e-16);  // np.spacing(1)
    }
    tables.R(t, k, a, m) = nd ? rc[nd - 1] : 0.0;
    for (size_t j = nd; j-- > 1;)
      if (pr[j] > pr[j - 1]) pr[j - 1] = pr[j];
    for (int r = 0; r < kR; ++r) {
      const size_t pi = static_cast<size_t>(
          std::lower_bound(rc.begin(), rc.end(), params.recall_thresholds[r]) - rc.begin());
      if (pi >= nd) {
        for (int rr = r; rr < kR; ++rr) tables.P(t, rr, k, a, m) = 0.0;
        break;
      }
      tables.P(t, r, k, a, m) = pr[pi];
    }
  }
}

// COCOeval.summarize's _summarize(ap=1): mean precision over the valid cells (one IoU threshold
// when t_only >= 0, one category when k_only >= 0).
double SummarizeAp(CocoTables& tables, int t_only, int a, int m, long k_only = -1) {
  std::vector<double> v;
  for (int t = 0; t < kT; ++t) {
    if (t_only >= 0 && t != t_only) continue;
    for (int r = 0; r < kR; ++r)
      for (size_t k = 0; k < tables.num_categories(); ++k)
        if (k_only < 0 || static_cast<long>(k) == k_only) v.push_back(tables.P(t, r, k, a, m));
  }
  return MeanValid(v);
}

// _summarize(ap=0): mean recall over IoU thresholds and categories.
double SummarizeAr(CocoTables& tables, int a, int m) {
  std::vector<double> v;
  for (int t = 0; t < kT; ++t)
    for (size_t k = 0; k < tables.num_categories(); ++k) v.push_back(tables.R(t, k, a, m));
  return MeanValid(v);
}

// The twelve numbers of COCOeval.summarize() and the per-category AP.
void Summarize(const CocoInputs& in, CocoTables& tables, CocoEvalResult& res) {
  res.map = SummarizeAp(tables, -1, 0, 2);
  res.map50 = SummarizeAp(tables, 0, 0, 2);
  res.map75 = SummarizeAp(tables, 5, 0, 2);
  res.map_small = SummarizeAp(tables, -1, 1, 2);
  res.map_medium = SummarizeAp(tables, -1, 2, 2);
  res.map_large = SummarizeAp(tables, -1, 3, 2);
  res.ar1 = SummarizeAr(tables, 0, 0);
  res.ar10 = SummarizeAr(tables, 0, 1);
  res.ar100 = SummarizeAr(tables, 0, 2);
  res.ar_small = SummarizeAr(tables, 1, 2);
  res.ar_medium = SummarizeAr(tables, 2, 2);
  res.ar_large = SummarizeAr(tables, 3, 2);
  for (size_t k = 0; k < in.cat_ids.size(); ++k) {
    CocoCategoryScores c;
    c.id = in.cat_ids[k];
    c.name = in.cat_names.at(c.id);
    c.ap = SummarizeAp(tables, -1, 0, 2, static_cast<long>(k));
    c.ap50 = SummarizeAp(tables, 0, 0, 2, static_cast<long>(k));
    for (const int64_t img : in.img_ids) {
      const auto gi = in.gts.find({img, c.id});
      if (gi != in.gts.end())
        for (const auto& g : gi->second) c.num_gt += !g.crowd;
      const auto di = in.dts.find({img, c.id});
      if (di != in.dts.end()) c.num_detections += di->second.size();
    }
    res.categories.push_back(c);
  }
}

}  // namespace

// pycocotools' order: prepare, evaluate (per image), accumulate, summarize.
CocoEvalResult EvaluateCocoBoxes(const io::CocoDataset& gt, const std::vector<io::CocoResult>& dt,
                                 const std::string& results_source) {
  CocoEvalResult res;
  const CocoInputs in = Prepare(gt, dt, results_source, res);
  const CocoParams params;
  CocoTables tables(in.cat_ids.size());
  for (size_t k = 0; k < in.cat_ids.size(); ++k) {
    const auto evals = EvaluateCategory(in, in.cat_ids[k], params);
    for (int a = 0; a < kA; ++a)
      for (int m = 0; m < kM; ++m)
        Accumulate(evals[static_cast<size_t>(a)], k, a, m, params, tables);
  }
  Summarize(in, tables, res);
  return res;
}

}  // namespace fungraph::eval
