#include <palpate/gravity_id/gravity_id.hpp>

#include <yaml-cpp/yaml.h>

#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <stdexcept>

namespace palpate::gravity_id {

Eigen::VectorXd predict(const robot::Model& model, robot::Data& data, const Eigen::VectorXd& pi,
                        const Eigen::VectorXd& q) {
  robot::gravity_regressor(model, data, q);
  return data.Y * pi;
}

namespace {
void stack(const robot::Model& model, robot::Data& data, const std::vector<Sample>& set, Eigen::MatrixXd& W,
           Eigen::VectorXd& T) {
  const int n = model.dof();
  const int p = static_cast<int>(data.Y.cols());
  W.resize(n * set.size(), p);
  T.resize(n * set.size());
  for (size_t k = 0; k < set.size(); ++k) {
    if (set[k].q.size() != n || set[k].tau.size() != n)
      throw std::invalid_argument("gravity identification: sample " + std::to_string(k) + " has the wrong size");
    robot::gravity_regressor(model, data, set[k].q);
    W.middleRows(n * k, n) = data.Y;
    T.segment(n * k, n) = set[k].tau;
  }
}

void errors(const robot::Model& model, robot::Data& data, const Eigen::VectorXd& pi, const std::vector<Sample>& set,
            Eigen::VectorXd& rms, Eigen::VectorXd* max) {
  const int n = model.dof();
  rms = Eigen::VectorXd::Zero(n);
  if (max) *max = Eigen::VectorXd::Zero(n);
  if (set.empty()) return;
  for (const Sample& s : set) {
    const Eigen::VectorXd e = predict(model, data, pi, s.q) - s.tau;
    rms += e.cwiseProduct(e);
    if (max) *max = max->cwiseMax(e.cwiseAbs());
  }
  rms = (rms / double(set.size())).cwiseSqrt();
}
}  // namespace

Fit identify(const robot::Model& model, const std::vector<Sample>& fit_set, const std::vector<Sample>& held_out) {
  if (fit_set.empty()) throw std::invalid_argument("gravity identification: no samples");
  robot::Data data(model);
  Eigen::MatrixXd W;
  Eigen::VectorXd T;
  stack(model, data, fit_set, W, T);
  // Columns scaled to unit norm so the rank decision does not depend on units.
  Eigen::VectorXd scale = W.colwise().norm().transpose();
  for (int c = 0; c < scale.size(); ++c) scale(c) = scale(c) > 1e-12 ? scale(c) : 1.0;
  const Eigen::MatrixXd Ws = W * scale.cwiseInverse().asDiagonal();
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(Ws);
  qr.setThreshold(1e-5);  // relative to the largest pivot; used by rank()
  const int rank = static_cast<int>(qr.rank());
  Fit fit;
  for (int i = 0; i < rank; ++i) fit.base_columns.push_back(static_cast<int>(qr.colsPermutation().indices()(i)));
  std::sort(fit.base_columns.begin(), fit.base_columns.end());
  Eigen::MatrixXd Wb(W.rows(), rank);
  for (int i = 0; i < rank; ++i) Wb.col(i) = W.col(fit.base_columns[i]);
  const Eigen::VectorXd pib = Wb.colPivHouseholderQr().solve(T);
  fit.pi = Eigen::VectorXd::Zero(W.cols());
  for (int i = 0; i < rank; ++i) fit.pi(fit.base_columns[i]) = pib(i);
  // Condition number of the column-scaled base regressor: how well the data pin Π_E down.
  Eigen::MatrixXd Wbs(W.rows(), rank);
  for (int i = 0; i < rank; ++i) Wbs.col(i) = Ws.col(fit.base_columns[i]);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Wbs);
  const auto& sv = svd.singularValues();
  fit.condition_number = sv(sv.size() - 1) > 0 ? sv(0) / sv(sv.size() - 1) : INFINITY;
  errors(model, data, fit.pi, fit_set, fit.fit_rms, nullptr);
  errors(model, data, fit.pi, held_out, fit.prediction_rms, &fit.prediction_max);
  fit.fit_samples = fit_set.size();
  fit.held_out_samples = held_out.size();
  return fit;
}

std::vector<Eigen::VectorXd> calibration_configurations(const robot::Model& model, size_t count, unsigned seed,
                                                        double margin) {
  std::mt19937 rng(seed);
  std::vector<Eigen::VectorXd> out;
  for (size_t k = 0; k < count; ++k) {
    Eigen::VectorXd q(model.dof());
    for (int i = 0; i < model.dof(); ++i) {
      const double lo = std::max(model.lower()(i), -3.0) + margin;
      const double hi = std::min(model.upper()(i), 3.0) - margin;
      q(i) = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    out.push_back(q);
  }
  return out;
}

std::vector<Sample> calibrate(ArmInterface& arm, const std::vector<Eigen::VectorXd>& configurations,
                              const CalibrationOptions& o, size_t* skipped) {
  std::vector<Sample> samples;
  size_t skip = 0;
  Eigen::VectorXd q, qd, effort;
  for (const Eigen::VectorXd& target : configurations) {
    arm.servo_jp(target);
    double t = 0, still = 0;
    bool settled = false;
    while (t < o.settle_timeout_s) {
      arm.wait(o.sample_period_s);
      t += o.sample_period_s;
      if (!arm.measured_js(q, qd, effort)) continue;
      still = qd.cwiseAbs().maxCoeff() < o.still_velocity ? still + o.sample_period_s : 0;
      if (still >= o.still_time_s) {
        settled = true;
        break;
      }
    }
    if (!settled) {
      ++skip;
      continue;
    }
    Sample s{Eigen::VectorXd::Zero(target.size()), Eigen::VectorXd::Zero(target.size())};
    int n = 0;
    for (double a = 0; a < o.average_time_s; a += o.sample_period_s) {
      arm.wait(o.sample_period_s);
      if (!arm.measured_js(q, qd, effort)) continue;
      s.q += q;
      s.tau += effort;
      ++n;
    }
    if (n == 0) {
      ++skip;
      continue;
    }
    s.q /= n;
    s.tau /= n;
    samples.push_back(s);
  }
  if (skipped) *skipped = skip;
  return samples;
}

void write_yaml(const std::string& path, const robot::Model& model, const Fit& fit, const std::string& provenance) {
  YAML::Emitter y;
  y << YAML::Comment("Gravity parameters Pi_E of " + std::string("the MTM") + ", identified by palpate (eq. 12).");
  y << YAML::BeginMap;
  y << YAML::Key << "provenance" << YAML::Value << provenance;
  y << YAML::Key << "links" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (const auto& l : model.massive_links()) y << l.name;
  y << YAML::EndSeq;
  y << YAML::Key << "parameters" << YAML::Value << YAML::Comment("per link: m [kg], m*c_x, m*c_y, m*c_z [kg*m] in the link frame")
    << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < fit.pi.size(); ++i) y << fit.pi(i);
  y << YAML::EndSeq;
  y << YAML::Key << "base_columns" << YAML::Value << YAML::Flow << fit.base_columns;
  y << YAML::Key << "report" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "fit_samples" << YAML::Value << fit.fit_samples;
  y << YAML::Key << "held_out_samples" << YAML::Value << fit.held_out_samples;
  y << YAML::Key << "condition_number" << YAML::Value << fit.condition_number;
  auto vec = [&](const char* key, const Eigen::VectorXd& v) {
    y << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < v.size(); ++i) y << v(i);
    y << YAML::EndSeq;
  };
  vec("fit_rms_Nm", fit.fit_rms);
  vec("prediction_rms_Nm", fit.prediction_rms);
  vec("prediction_max_Nm", fit.prediction_max);
  y << YAML::EndMap << YAML::EndMap;
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write the gravity parameter file");
  out << y.c_str() << "\n";
}

Eigen::VectorXd read_parameters(const std::string& path, const robot::Model& model) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": cannot read gravity parameters: " + e.what());
  }
  const YAML::Node p = root["parameters"];
  const size_t expected = 4 * model.massive_links().size();
  if (!p || !p.IsSequence() || p.size() != expected)
    throw std::runtime_error(path + ": 'parameters' must be a list of " + std::to_string(expected) + " numbers");
  Eigen::VectorXd pi(expected);
  for (size_t i = 0; i < expected; ++i) {
    pi(i) = p[i].as<double>();
    if (!std::isfinite(pi(i))) throw std::runtime_error(path + ": parameter " + std::to_string(i) + " is not finite");
  }
  return pi;
}

}  // namespace palpate::gravity_id
