// toonface train-asm-ranker CANDIDATES.csv... --model IN.tfasm -o OUT.tfasm: learns fit()'s choice
// among photo-fit starts (a StartRanker) from the candidates of `eval-landmarks --candidates`, and
// writes the model with it (model file version 2).
#include "commands.h"
#include "common.h"
#include "tracking/asm.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

namespace toonface::cli {
namespace {

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

// "S:DX:DY:R,..." -> starts.
std::vector<BoxStart> parse_starts(const std::string& text) {
  std::vector<BoxStart> starts;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    BoxStart b;
    char c1 = 0, c2 = 0, c3 = 0, extra = 0;
    if (std::sscanf(item.c_str(), "%f %c %f %c %f %c %f %c", &b.scale, &c1, &b.dx, &c2, &b.dy, &c3,
                    &b.rotation, &extra) != 7 ||
        c1 != ':' || c2 != ':' || c3 != ':' || !(b.scale > 0.2f && b.scale < 5.f) || !std::isfinite(b.dx) ||
        !std::isfinite(b.dy) || !std::isfinite(b.rotation))
      throw std::invalid_argument("--starts: '" + item + "' is not SCALE:DX:DY:ROTATION");
    starts.push_back(b);
  }
  if (starts.empty()) throw std::invalid_argument("--starts: no start given");
  return starts;
}

bool same_start(const BoxStart& a, const BoxStart& b) {
  return std::abs(a.scale - b.scale) < 1e-4f && std::abs(a.dx - b.dx) < 1e-4f &&
         std::abs(a.dy - b.dy) < 1e-4f && std::abs(a.rotation - b.rotation) < 1e-4f;
}

// One CSV of eval-landmarks --candidates -> its faces' candidates for `starts` (faces missing a start
// are skipped).
std::vector<RankerFace> read_candidates(const std::string& path, const std::vector<BoxStart>& starts) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read candidates '" + path + "'");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error("candidates '" + path + "' is empty");
  const std::vector<std::string> header = split_csv_line(line);
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  auto need = [&](const std::string& name) {
    auto it = col.find(name);
    if (it == col.end())
      throw std::runtime_error("candidates '" + path + "' has no column '" + name +
                               "' (write it with eval-landmarks --candidates)");
    return it->second;
  };
  const char* parts[5] = {"jaw", "brows", "nose", "eyes", "mouth"};
  const size_t c_name = need("name"), c_scale = need("scale"), c_dx = need("dx"), c_dy = need("dy"),
               c_rot = need("rotation"), c_nme = need("nme"), c_q = need("quality"),
               c_qd = need("quality_raw_direct"), c_qm = need("quality_raw_mirrored"),
               c_dis = need("disagreement"), c_lsd = need("last_step_direct"),
               c_lsm = need("last_step_mirrored"), c_psd = need("prev_step_direct"),
               c_psm = need("prev_step_mirrored"), c_snd = need("shape_norm_direct"),
               c_snm = need("shape_norm_mirrored"), c_cd = need("clamped_direct"),
               c_cm = need("clamped_mirrored"), c_ls = need("log_scale"), c_ox = need("offset_x"),
               c_oy = need("offset_y"), c_roll = need("roll"), c_x0 = need("x0");
  size_t c_part[2][5];
  for (int p = 0; p < 5; ++p) {
    c_part[0][p] = need(std::string("part_") + parts[p] + "_direct");
    c_part[1][p] = need(std::string("part_") + parts[p] + "_mirrored");
  }
  if (c_x0 + 2 * kNumLandmarks > header.size())
    throw std::runtime_error("candidates '" + path + "' lacks the shape columns");
  std::map<std::string, RankerFace> faces;
  std::vector<std::string> order;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::vector<std::string> v = split_csv_line(line);
    const std::string where = "candidates '" + path + "' line " + std::to_string(line_no);
    if (v.size() != header.size())
      throw std::runtime_error(where + ": " + std::to_string(v.size()) + " fields, the header has " +
                               std::to_string(header.size()));
    auto num = [&](size_t c) {
      char* end = nullptr;
      const float x = std::strtof(v[c].c_str(), &end);
      if (v[c].empty() || *end != '\0' || !std::isfinite(x))
        throw std::runtime_error(where + ": '" + v[c] + "' in column '" + header[c] + "' is not a number");
      return x;
    };
    PhotoFit c;
    c.start = {num(c_scale), num(c_dx), num(c_dy), num(c_rot)};
    size_t slot = starts.size();
    for (size_t s = 0; s < starts.size(); ++s)
      if (same_start(c.start, starts[s])) slot = s;
    if (slot == starts.size()) continue;
    c.fit.quality = num(c_q);
    c.direct.quality_raw = num(c_qd);
    c.mirrored.quality_raw = num(c_qm);
    for (int p = 0; p < 5; ++p) {
      c.direct.part_quality[p] = num(c_part[0][p]);
      c.mirrored.part_quality[p] = num(c_part[1][p]);
    }
    c.disagreement = num(c_dis);
    c.direct.last_step = num(c_lsd);
    c.mirrored.last_step = num(c_lsm);
    c.direct.prev_step = num(c_psd);
    c.mirrored.prev_step = num(c_psm);
    c.direct.shape_norm = num(c_snd);
    c.mirrored.shape_norm = num(c_snm);
    c.direct.clamped = static_cast<int>(num(c_cd));
    c.mirrored.clamped = static_cast<int>(num(c_cm));
    c.log_scale = num(c_ls);
    c.offset_x = num(c_ox);
    c.offset_y = num(c_oy);
    c.roll = num(c_roll);
    for (int i = 0; i < kNumLandmarks; ++i) {
      c.fit.landmarks(i, 0) = num(c_x0 + 2 * i);
      c.fit.landmarks(i, 1) = num(c_x0 + 2 * i + 1);
    }
    const std::string& name = v[c_name];
    auto [it, fresh] = faces.try_emplace(name);
    if (fresh) {
      order.push_back(name);
      it->second.candidates.resize(starts.size());
      it->second.nme.assign(starts.size(), -1.f);
    }
    it->second.candidates[slot] = c;
    it->second.nme[slot] = num(c_nme);
  }
  std::vector<RankerFace> out;
  for (const std::string& name : order) {
    const RankerFace& f = faces[name];
    bool complete = true;
    for (float e : f.nme) complete = complete && e >= 0;
    if (complete) out.push_back(f);
  }
  if (out.empty())
    throw std::runtime_error("candidates '" + path + "' has no face with a candidate for every start");
  return out;
}

struct Choice {
  int failures = 0;
  double nme_sum = 0;
  int n = 0;
  void add(float e) {
    failures += e > 0.08f;
    nme_sum += e;
    ++n;
  }
  std::string text() const {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%d/%d failures, NME mean %.4f", failures, n, n ? nme_sum / n : 0.0);
    return buf;
  }
};

}  // namespace

void add_train_asm_ranker_command(CLI::App& app) {
  struct Args {
    std::vector<std::string> candidates;
    std::string model, output, starts = "1:0:0:0,1:0:0:-0.225,1:0:0:0.225";
    float ridge = 0.1f, clip = 0.15f;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "train-asm-ranker",
      "Learn the ASM's choice among photo-fit starts from eval-landmarks --candidates files (each from a "
      "model that did not see its faces) and write the model with it");
  cmd->add_option("candidates", args->candidates, "candidate CSVs (one per validation fold)")->required();
  cmd->add_option("--model", args->model, "ASM model to add the ranker to")->required();
  cmd->add_option("-o,--output", args->output, "model file to write (version 2: model + ranker)")->required();
  cmd->add_option(
      "--starts", args->starts,
      "the starts fit() tries, SCALE:DX:DY:ROTATION (relative to the box prior), comma separated; "
      "every one must be in the candidate files");
  cmd->add_option("--ridge", args->ridge, "ridge strength on standardized features");
  cmd->add_option("--clip", args->clip, "NME target clipped at this value");
  cmd->callback([args] {
    const std::vector<BoxStart> starts = parse_starts(args->starts);
    ActiveShapeModel model = ActiveShapeModel::load(args->model);
    std::vector<std::vector<RankerFace>> files;
    size_t total = 0;
    for (const std::string& path : args->candidates) {
      files.push_back(read_candidates(path, starts));
      total += files.back().size();
    }
    // Leave one file (fold) out: how the ranker chooses on faces it was not fitted to.
    if (files.size() > 1) {
      Choice first, cost, ranked, oracle;
      for (size_t k = 0; k < files.size(); ++k) {
        std::vector<RankerFace> train;
        for (size_t j = 0; j < files.size(); ++j)
          if (j != k) train.insert(train.end(), files[j].begin(), files[j].end());
        const StartRanker r = fit_start_ranker(train, starts, args->ridge, args->clip);
        for (const RankerFace& f : files[k]) {
          size_t by_cost = 0, by_rank = 0, best = 0;
          for (size_t i = 1; i < f.candidates.size(); ++i) {
            if (photo_fit_cost(f.candidates[i], kDefaultDisagreementWeight) <
                photo_fit_cost(f.candidates[by_cost], kDefaultDisagreementWeight))
              by_cost = i;
            if (r.predict(f.candidates, i) < r.predict(f.candidates, by_rank)) by_rank = i;
            if (f.nme[i] < f.nme[best]) best = i;
          }
          first.add(f.nme[0]);
          cost.add(f.nme[by_cost]);
          ranked.add(f.nme[by_rank]);
          oracle.add(f.nme[best]);
        }
      }
      std::printf("train-asm-ranker: leave-one-file-out over %zu faces, %zu starts:\n", total, starts.size());
      std::printf("  first start only : %s\n", first.text().c_str());
      std::printf("  hand-made cost   : %s\n", cost.text().c_str());
      std::printf("  ranker           : %s\n", ranked.text().c_str());
      std::printf("  oracle (truth)   : %s\n", oracle.text().c_str());
    }
    std::vector<RankerFace> all;
    for (const auto& f : files) all.insert(all.end(), f.begin(), f.end());
    model.set_ranker(fit_start_ranker(all, starts, args->ridge, args->clip));
    model.save(args->output);
    std::printf("train-asm-ranker: wrote %s (ranker over %zu starts, fitted on %zu faces)\n",
                args->output.c_str(), starts.size(), total);
  });
}

}  // namespace toonface::cli
