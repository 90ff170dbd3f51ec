// gelos — clean: the Ceres adapter. The only file of gelos that includes
// Ceres. Ceres's C API (ceres/c_api.h) takes no solver options and prints
// its report to standard output, so the window problem is built here with
// the C++ API, with the options gelos needs, and the library stays silent:
// logging_type SILENT, no progress to stdout, and glog's threshold raised
// when the host program has not set up glog itself.
//
// Residuals of a window (see gelos_clean.h for the model):
//   model:  target_w * (x - target), 3 per unknown sample, Huber loss;
//   d2/d3:  w * (2nd or 3rd difference) along time, 3 per run of 3 or 4
//           consecutive samples with values, at least one unknown;
//   pair:   weight * (distance outside [lo, hi]), 1 per frame and pair
//           with at least one unknown.
// All Jacobians are analytic.
#include <glog/logging.h>

#include <ceres/ceres.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <mutex>
#include <new>
#include <vector>

#include "ceres_adapter.h"

namespace
{

class ModelCost final : public ceres::SizedCostFunction<3, 3>
{
  public:
    ModelCost(const double *target, double w) : w_(w)
    {
        std::memcpy(t_, target, sizeof t_);
    }
    bool Evaluate(double const *const *p, double *r, double **j) const override
    {
        for (int k = 0; k < 3; k++)
            r[k] = w_ * (p[0][k] - t_[k]);
        if (j && j[0]) {
            std::memset(j[0], 0, 9 * sizeof(double));
            j[0][0] = j[0][4] = j[0][8] = w_;
        }
        return true;
    }

  private:
    double t_[3];
    double w_;
};

// c0 x0 + c1 x1 + ... per axis, for N consecutive samples.
template <int N> class DiffCost;

template <> class DiffCost<3> final : public ceres::SizedCostFunction<3, 3, 3, 3>
{
  public:
    explicit DiffCost(double w) : w_(w) {}
    bool Evaluate(double const *const *p, double *r, double **j) const override
    {
        static const double c[3] = {1.0, -2.0, 1.0};
        for (int k = 0; k < 3; k++)
            r[k] = w_ * (c[0] * p[0][k] + c[1] * p[1][k] + c[2] * p[2][k]);
        if (j)
            for (int b = 0; b < 3; b++)
                if (j[b]) {
                    std::memset(j[b], 0, 9 * sizeof(double));
                    j[b][0] = j[b][4] = j[b][8] = w_ * c[b];
                }
        return true;
    }

  private:
    double w_;
};

template <> class DiffCost<4> final : public ceres::SizedCostFunction<3, 3, 3, 3, 3>
{
  public:
    explicit DiffCost(double w) : w_(w) {}
    bool Evaluate(double const *const *p, double *r, double **j) const override
    {
        static const double c[4] = {-1.0, 3.0, -3.0, 1.0};
        for (int k = 0; k < 3; k++)
            r[k] = w_ * (c[0] * p[0][k] + c[1] * p[1][k] + c[2] * p[2][k] + c[3] * p[3][k]);
        if (j)
            for (int b = 0; b < 4; b++)
                if (j[b]) {
                    std::memset(j[b], 0, 9 * sizeof(double));
                    j[b][0] = j[b][4] = j[b][8] = w_ * c[b];
                }
        return true;
    }

  private:
    double w_;
};

// Hinge on the distance between two markers.
class PairCost final : public ceres::SizedCostFunction<1, 3, 3>
{
  public:
    PairCost(double lo, double hi, double w) : lo_(lo), hi_(hi), w_(w) {}
    bool Evaluate(double const *const *p, double *r, double **j) const override
    {
        double u[3], dist = 0, g = 0;
        for (int k = 0; k < 3; k++) {
            u[k] = p[0][k] - p[1][k];
            dist += u[k] * u[k];
        }
        dist = std::sqrt(dist);
        if (dist > hi_) {
            r[0] = w_ * (dist - hi_);
            g = w_;
        } else if (dist < lo_) {
            r[0] = w_ * (lo_ - dist);
            g = -w_;
        } else {
            r[0] = 0;
        }
        if (j) {
            for (int k = 0; k < 3; k++) {
                double dk = dist > 1e-12 ? g * u[k] / dist : 0.0;
                if (j[0])
                    j[0][k] = dk;
                if (j[1])
                    j[1][k] = -dk;
            }
        }
        return true;
    }

  private:
    double lo_, hi_, w_;
};

void quiet_logging()
{
    static std::once_flag once;
    std::call_once(once, [] {
        // A host that set up glog keeps its own settings.
        if (!google::IsGoogleLoggingInitialized())
            FLAGS_minloglevel = google::GLOG_FATAL;
    });
}

void set_err(char *err, size_t n, const char *msg)
{
    if (err && n)
        std::snprintf(err, n, "%s", msg);
}

uint8_t state_of(const cs_window *w, size_t t, size_t m)
{
    return w->state[t * w->n_markers + m];
}

double *x_of(cs_window *w, size_t t, size_t m)
{
    return w->x + (t * w->n_markers + m) * 3;
}

// The model residual of every unknown sample (Huber loss when w->huber is
// set; `huber` stays the caller's). Returns how many samples are unknown.
size_t add_model_terms(ceres::Problem &problem, cs_window *w, ceres::LossFunction *huber)
{
    const size_t T = w->n_frames, M = w->n_markers;
    size_t n_unknown = 0;
    for (size_t t = 0; t < T; t++)
        for (size_t m = 0; m < M; m++) {
            if (state_of(w, t, m) != CS_UNKNOWN)
                continue;
            n_unknown++;
            problem.AddResidualBlock(
                new ModelCost(w->target + (t * M + m) * 3, w->target_w[t * M + m]), huber,
                x_of(w, t, m));
        }
    return n_unknown;
}

// The 2nd and 3rd differences along time of each marker: one term per run
// of 3 (or 4) consecutive samples with values, at least one unknown.
void add_smoothness_terms(ceres::Problem &problem, cs_window *w)
{
    const size_t T = w->n_frames, M = w->n_markers;
    for (size_t m = 0; m < M; m++) {
        for (size_t t = 0; t + 2 < T && w->w_d2 > 0; t++) {
            int any = 0, ok = 1;
            for (size_t q = 0; q < 3; q++) {
                ok &= state_of(w, t + q, m) != CS_ABSENT;
                any |= state_of(w, t + q, m) == CS_UNKNOWN;
            }
            if (ok && any)
                problem.AddResidualBlock(new DiffCost<3>(w->w_d2), nullptr, x_of(w, t, m),
                                         x_of(w, t + 1, m), x_of(w, t + 2, m));
        }
        for (size_t t = 0; t + 3 < T && w->w_d3 > 0; t++) {
            int any = 0, ok = 1;
            for (size_t q = 0; q < 4; q++) {
                ok &= state_of(w, t + q, m) != CS_ABSENT;
                any |= state_of(w, t + q, m) == CS_UNKNOWN;
            }
            if (ok && any)
                problem.AddResidualBlock(new DiffCost<4>(w->w_d3), nullptr, x_of(w, t, m),
                                         x_of(w, t + 1, m), x_of(w, t + 2, m), x_of(w, t + 3, m));
        }
    }
}

// The distance hinge of each pair in every frame where both markers have
// values and one is unknown; pairs naming no local marker, or one twice,
// are passed over.
void add_pair_terms(ceres::Problem &problem, cs_window *w)
{
    const size_t T = w->n_frames, M = w->n_markers;
    for (size_t k = 0; k < w->n_pairs; k++) {
        const cs_pair *pr = &w->pairs[k];
        if (pr->a >= M || pr->b >= M || pr->a == pr->b)
            continue;
        for (size_t t = 0; t < T; t++) {
            uint8_t sa = state_of(w, t, pr->a), sb = state_of(w, t, pr->b);
            if (sa == CS_ABSENT || sb == CS_ABSENT)
                continue;
            if (sa != CS_UNKNOWN && sb != CS_UNKNOWN)
                continue;
            problem.AddResidualBlock(new PairCost(pr->lo, pr->hi, pr->weight), nullptr,
                                     x_of(w, t, pr->a), x_of(w, t, pr->b));
        }
    }
}

// Observed context is data, not unknown.
void fix_context(ceres::Problem &problem, cs_window *w)
{
    for (size_t t = 0; t < w->n_frames; t++)
        for (size_t m = 0; m < w->n_markers; m++)
            if (state_of(w, t, m) == CS_FIXED && problem.HasParameterBlock(x_of(w, t, m)))
                problem.SetParameterBlockConstant(x_of(w, t, m));
}

// The solver's options: a sparse Cholesky when a sparse library is there
// (else dense QR), one thread so every run gives the same bytes, silent.
ceres::Solver::Options solver_options(const cs_window *w)
{
    ceres::Solver::Options so;
    if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
        so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
        so.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    } else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
        so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
        so.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
    } else {
        so.linear_solver_type = ceres::DENSE_QR;
    }
    so.max_num_iterations = w->max_iterations > 0 ? w->max_iterations : 30;
    so.num_threads = 1; // same bytes on every run
    so.minimizer_progress_to_stdout = false;
    so.logging_type = ceres::SILENT;
    so.function_tolerance = 1e-8;
    so.gradient_tolerance = 1e-10;
    so.parameter_tolerance = 1e-9;
    return so;
}

// Whether every unknown sample came back finite.
bool solution_finite(cs_window *w)
{
    for (size_t t = 0; t < w->n_frames; t++)
        for (size_t m = 0; m < w->n_markers; m++)
            if (state_of(w, t, m) == CS_UNKNOWN) {
                const double *v = x_of(w, t, m);
                if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
                    return false;
            }
    return true;
}

} // namespace

extern "C" gelos_status cs_solve_window(cs_window *w, char *err, size_t n)
{
    if (err && n)
        err[0] = '\0';
    if (!w || !w->x || !w->state || !w->target || !w->target_w) {
        set_err(err, n, "cs_solve_window: NULL argument");
        return GELOS_ERR_INVALID;
    }
    try {
        quiet_logging();
        ceres::Problem::Options po;
        po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
        ceres::Problem problem(po);
        std::unique_ptr<ceres::LossFunction> huber;
        if (w->huber > 0)
            huber.reset(new ceres::HuberLoss(w->huber));
        if (add_model_terms(problem, w, huber.get()) == 0)
            return GELOS_OK;
        add_smoothness_terms(problem, w);
        add_pair_terms(problem, w);
        fix_context(problem, w);

        ceres::Solver::Options so = solver_options(w);
        ceres::Solver::Summary sum;
        ceres::Solve(so, &problem, &sum);
        w->iterations = (int)sum.iterations.size();
        w->initial_cost = sum.initial_cost;
        w->final_cost = sum.final_cost;
        if (!sum.IsSolutionUsable()) {
            set_err(err, n, sum.message.c_str());
            return GELOS_ERR_DEPENDENCY;
        }
        if (!solution_finite(w)) {
            set_err(err, n, "the solver returned a non-finite value");
            return GELOS_ERR_NUMERIC;
        }
        return GELOS_OK;
    } catch (const std::bad_alloc &) {
        set_err(err, n, "out of memory in the solver");
        return GELOS_ERR_NOMEM;
    } catch (const std::exception &e) {
        set_err(err, n, e.what());
        return GELOS_ERR_DEPENDENCY;
    } catch (...) {
        set_err(err, n, "unknown failure in the solver");
        return GELOS_ERR_DEPENDENCY;
    }
}
