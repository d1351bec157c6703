#include "engine/ratings.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

namespace tabula {

namespace {

// Natural-log units per Elo point: P = 1/(1 + e^-(k d)) with k = ln 10 / 400.
constexpr double kEloScale = 400.0 / std::numbers::ln10;

// A dense symmetric matrix, row-major; the fits here have tens of entrants.
struct Matrix {
  int size = 0;
  std::vector<double> values;
  explicit Matrix(int n) : size(n), values(static_cast<std::size_t>(n) * n, 0.0) {}
  double& at(int row, int column) { return values[static_cast<std::size_t>(row) * size + column]; }
  double at(int row, int column) const {
    return values[static_cast<std::size_t>(row) * size + column];
  }
};

// In-place Cholesky factor L (lower triangle) of a positive definite matrix.
// Returns false when the matrix is not (numerically) positive definite.
bool cholesky(Matrix& m) {
  for (int j = 0; j < m.size; ++j) {
    double diagonal = m.at(j, j);
    for (int k = 0; k < j; ++k) diagonal -= m.at(j, k) * m.at(j, k);
    if (!(diagonal > 0)) return false;
    m.at(j, j) = std::sqrt(diagonal);
    for (int i = j + 1; i < m.size; ++i) {
      double sum = m.at(i, j);
      for (int k = 0; k < j; ++k) sum -= m.at(i, k) * m.at(j, k);
      m.at(i, j) = sum / m.at(j, j);
    }
  }
  return true;
}

// Solves L L^T x = b for a factor from cholesky().
std::vector<double> cholesky_solve(const Matrix& factor, std::vector<double> b) {
  const int n = factor.size;
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < i; ++k) b[i] -= factor.at(i, k) * b[k];
    b[i] /= factor.at(i, i);
  }
  for (int i = n - 1; i >= 0; --i) {
    for (int k = i + 1; k < n; ++k) b[i] -= factor.at(k, i) * b[k];
    b[i] /= factor.at(i, i);
  }
  return b;
}

// log(1 / (1 + e^-x)) without overflow.
double log_logistic(double x) {
  return x >= 0 ? -std::log1p(std::exp(-x)) : x - std::log1p(std::exp(x));
}

double logistic(double x) {
  return x >= 0 ? 1.0 / (1.0 + std::exp(-x)) : std::exp(x) / (1.0 + std::exp(x));
}

// The games summed per ordered pair: points[i][j] is what i scored against j and
// games[i][j] how many games they played (symmetric).
struct PairTotals {
  Matrix points;
  Matrix games;
  explicit PairTotals(int n) : points(n), games(n) {}
};

PairTotals pair_totals(int entrants, std::span<const GameResult> results) {
  PairTotals totals(entrants);
  for (const GameResult& game : results) {
    assert(game.a >= 0 && game.a < entrants && game.b >= 0 && game.b < entrants);
    assert(game.a != game.b);
    assert(game.score_a >= 0 && game.score_a <= 1);
    totals.points.at(game.a, game.b) += game.score_a;
    totals.points.at(game.b, game.a) += 1 - game.score_a;
    totals.games.at(game.a, game.b) += 1;
    totals.games.at(game.b, game.a) += 1;
  }
  return totals;
}

// Whether every entrant reaches every other along "scored something against"
// edges, i.e. the maximum-likelihood estimate exists (Hunter 2004, Assumption 1).
bool strongly_connected(const Matrix& points) {
  const int n = points.size;
  if (n <= 1) return true;
  // Strongly connected iff entrant 0 reaches everyone and everyone reaches 0.
  for (bool forward : {true, false}) {
    std::vector<char> seen(n, 0);
    std::vector<int> stack{0};
    seen[0] = 1;
    int reached = 1;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      for (int j = 0; j < n; ++j) {
        const double scored = forward ? points.at(i, j) : points.at(j, i);
        if (!seen[j] && scored > 0) {
          seen[j] = 1;
          ++reached;
          stack.push_back(j);
        }
      }
    }
    if (reached != n) return false;
  }
  return true;
}

// The log-likelihood of strengths theta (natural-log scale), its gradient and the
// observed information (negative Hessian), with `prior` virtual draws per entrant
// against a fixed opponent at 0.
struct Fit {
  double log_likelihood = 0;
  std::vector<double> gradient;
  Matrix information;
  explicit Fit(int n) : gradient(n, 0.0), information(n) {}
};

Fit evaluate(const PairTotals& totals, const std::vector<double>& theta, double prior) {
  const int n = totals.points.size;
  Fit fit(n);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double played = totals.games.at(i, j);
      if (played == 0) continue;
      const double d = theta[i] - theta[j];
      const double p = logistic(d);
      fit.log_likelihood +=
          totals.points.at(i, j) * log_logistic(d) + totals.points.at(j, i) * log_logistic(-d);
      const double residual = totals.points.at(i, j) - played * p;
      fit.gradient[i] += residual;
      fit.gradient[j] -= residual;
      const double curvature = played * p * (1 - p);
      fit.information.at(i, i) += curvature;
      fit.information.at(j, j) += curvature;
      fit.information.at(i, j) -= curvature;
      fit.information.at(j, i) -= curvature;
    }
    if (prior > 0) {
      const double p = logistic(theta[i]);
      fit.log_likelihood += prior * 0.5 * (log_logistic(theta[i]) + log_logistic(-theta[i]));
      fit.gradient[i] += prior * (0.5 - p);
      fit.information.at(i, i) += prior * p * (1 - p);
    }
  }
  return fit;
}

// The information restricted to the free coordinates (all, or all but entrant 0
// when the plain likelihood is invariant under a shift and entrant 0 is pinned).
Matrix restrict(const Matrix& m, int first) {
  Matrix r(m.size - first);
  for (int i = first; i < m.size; ++i)
    for (int j = first; j < m.size; ++j) r.at(i - first, j - first) = m.at(i, j);
  return r;
}

}  // namespace

double elo_difference(double score) {
  assert(score > 0 && score < 1);
  return -400.0 * std::log10(1.0 / score - 1.0);
}

double expected_score(double difference) {
  return 1.0 / (1.0 + std::pow(10.0, -difference / 400.0));
}

MatchStats match_stats(int wins, int draws, int losses) {
  assert(wins >= 0 && draws >= 0 && losses >= 0);
  MatchStats stats;
  stats.wins = wins;
  stats.draws = draws;
  stats.losses = losses;
  stats.games = wins + draws + losses;
  if (stats.games == 0) return stats;
  const double n = stats.games;
  const double s = (wins + 0.5 * draws) / n;
  stats.score = s;
  const double variance =
      (wins * (1 - s) * (1 - s) + draws * (0.5 - s) * (0.5 - s) + losses * s * s) / n;
  const double deviation = std::sqrt(variance / n);
  if (deviation == 0) {
    // No spread: all draws (s = 1/2), all wins or all losses.
    stats.los = s > 0.5 ? 1.0 : s < 0.5 ? 0.0 : 0.5;
  } else {
    stats.los = 0.5 * (1 + std::erf((s - 0.5) / (std::sqrt(2.0) * deviation)));
  }
  if (s <= 0 || s >= 1) return stats;
  stats.elo = elo_difference(s);
  const double low = s - 1.96 * deviation;
  const double high = s + 1.96 * deviation;
  if (low > 0 && high < 1) stats.elo_error = (elo_difference(high) - elo_difference(low)) / 2;
  return stats;
}

FieldRatings bradley_terry(int entrants, std::span<const GameResult> games,
                           BradleyTerryOptions options) {
  assert(entrants >= 0);
  assert(options.prior_draws > 0);
  assert(!options.anchor || (options.anchor->entrant >= 0 && options.anchor->entrant < entrants));
  FieldRatings out;
  out.entrants.resize(entrants);
  if (entrants == 0) return out;
  const PairTotals totals = pair_totals(entrants, games);
  out.regularised = !strongly_connected(totals.points);
  const double prior = out.regularised ? options.prior_draws : 0.0;
  // Without the prior the likelihood only sees differences: pin entrant 0 at 0.
  const int first = out.regularised ? 0 : 1;

  // Newton's method with step halving on the concave log-likelihood (strictly
  // concave in the free coordinates, so the maximum is unique).
  std::vector<double> theta(entrants, 0.0);
  Fit fit = evaluate(totals, theta, prior);
  for (int iteration = 0; iteration < 200; ++iteration) {
    Matrix factor = restrict(fit.information, first);
    if (factor.size == 0 || !cholesky(factor)) break;
    const std::vector<double> step = cholesky_solve(
        factor, std::vector<double>(fit.gradient.begin() + first, fit.gradient.end()));
    double largest = 0;
    for (double x : step) largest = std::max(largest, std::abs(x));
    double scale = 1;
    bool improved = false;
    for (int halving = 0; halving < 60; ++halving, scale /= 2) {
      std::vector<double> trial = theta;
      for (int i = first; i < entrants; ++i) trial[i] += scale * step[i - first];
      Fit next = evaluate(totals, trial, prior);
      if (next.log_likelihood >= fit.log_likelihood) {
        theta = std::move(trial);
        fit = std::move(next);
        improved = true;
        break;
      }
    }
    if (!improved || largest * scale < 1e-9 / kEloScale) break;
  }

  // Covariance of theta: the inverse information over the free coordinates (rows
  // and columns of a pinned entrant 0 stay zero).
  Matrix covariance(entrants);
  Matrix factor = restrict(fit.information, first);
  if (factor.size > 0 && cholesky(factor)) {
    for (int column = first; column < entrants; ++column) {
      std::vector<double> unit(factor.size, 0.0);
      unit[column - first] = 1;
      const std::vector<double> inverse = cholesky_solve(factor, std::move(unit));
      for (int row = first; row < entrants; ++row)
        covariance.at(row, column) = inverse[row - first];
    }
  }

  // Normalise: each rating minus the mean (or minus the anchor), with the variance
  // of that contrast.
  std::vector<double> rating(entrants);
  for (int i = 0; i < entrants; ++i) rating[i] = kEloScale * theta[i];
  if (options.anchor) {
    const int a = options.anchor->entrant;
    const double shift = options.anchor->rating - rating[a];
    for (int i = 0; i < entrants; ++i) {
      const double variance = covariance.at(i, i) + covariance.at(a, a) - 2 * covariance.at(i, a);
      out.entrants[i] = {rating[i] + shift, kEloScale * std::sqrt(std::max(0.0, variance))};
    }
  } else {
    double mean = 0;
    for (double r : rating) mean += r / entrants;
    std::vector<double> row_mean(entrants, 0.0);
    double grand_mean = 0;
    for (int i = 0; i < entrants; ++i) {
      for (int j = 0; j < entrants; ++j) row_mean[i] += covariance.at(i, j) / entrants;
      grand_mean += row_mean[i] / entrants;
    }
    for (int i = 0; i < entrants; ++i) {
      const double variance = covariance.at(i, i) - 2 * row_mean[i] + grand_mean;
      out.entrants[i] = {rating[i] - mean, kEloScale * std::sqrt(std::max(0.0, variance))};
    }
  }
  return out;
}

Glicko2Rating glicko2_update(Glicko2Rating player, std::span<const Glicko2Game> games, double tau) {
  assert(tau > 0);
  // Step 2: to the Glicko-2 scale (173.7178 = 400 / ln 10).
  constexpr double kScale = 173.7178;
  const double mu = (player.rating - 1500) / kScale;
  const double phi = player.deviation / kScale;
  const double sigma = player.volatility;
  if (games.empty()) {
    // Step 6 alone: the deviation grows by the volatility.
    player.deviation = kScale * std::sqrt(phi * phi + sigma * sigma);
    return player;
  }
  // Steps 3 and 4: estimated variance v and improvement delta.
  const auto g = [](double phi_j) {
    return 1 / std::sqrt(1 + 3 * phi_j * phi_j / (std::numbers::pi * std::numbers::pi));
  };
  double inverse_v = 0;
  double sum = 0;  // sum of g(phi_j) (s_j - E_j)
  for (const Glicko2Game& game : games) {
    const double mu_j = (game.opponent_rating - 1500) / kScale;
    const double g_j = g(game.opponent_deviation / kScale);
    const double expected = 1 / (1 + std::exp(-g_j * (mu - mu_j)));
    inverse_v += g_j * g_j * expected * (1 - expected);
    sum += g_j * (game.score - expected);
  }
  const double v = 1 / inverse_v;
  const double delta = v * sum;

  // Step 5: the new volatility, the root of f by the Illinois algorithm.
  const double a = std::log(sigma * sigma);
  const auto f = [&](double x) {
    const double ex = std::exp(x);
    const double denominator = phi * phi + v + ex;
    return ex * (delta * delta - phi * phi - v - ex) / (2 * denominator * denominator) -
           (x - a) / (tau * tau);
  };
  constexpr double kEpsilon = 0.000001;
  double lower = a;
  double upper;
  if (delta * delta > phi * phi + v) {
    upper = std::log(delta * delta - phi * phi - v);
  } else {
    int k = 1;
    while (f(a - k * tau) < 0) ++k;
    upper = a - k * tau;
  }
  double f_lower = f(lower);
  double f_upper = f(upper);
  while (std::abs(upper - lower) > kEpsilon) {
    const double c = lower + (lower - upper) * f_lower / (f_upper - f_lower);
    const double f_c = f(c);
    if (f_c * f_upper <= 0) {
      lower = upper;
      f_lower = f_upper;
    } else {
      f_lower /= 2;
    }
    upper = c;
    f_upper = f_c;
  }
  const double new_sigma = std::exp(lower / 2);

  // Steps 6-8: new deviation and rating, back to the Glicko scale.
  const double phi_star = std::sqrt(phi * phi + new_sigma * new_sigma);
  const double new_phi = 1 / std::sqrt(1 / (phi_star * phi_star) + 1 / v);
  const double new_mu = mu + new_phi * new_phi * sum;
  return {kScale * new_mu + 1500, kScale * new_phi, new_sigma};
}

}  // namespace tabula
