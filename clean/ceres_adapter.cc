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
        const size_t T = w->n_frames, M = w->n_markers;
        auto st = [&](size_t t, size_t m) { return w->state[t * M + m]; };
        auto px = [&](size_t t, size_t m) { return w->x + (t * M + m) * 3; };

        ceres::Problem::Options po;
        po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
        ceres::Problem problem(po);
        std::unique_ptr<ceres::LossFunction> huber;
        if (w->huber > 0)
            huber.reset(new ceres::HuberLoss(w->huber));
        size_t n_unknown = 0;

        for (size_t t = 0; t < T; t++)
            for (size_t m = 0; m < M; m++) {
                if (st(t, m) != CS_UNKNOWN)
                    continue;
                n_unknown++;
                problem.AddResidualBlock(
                    new ModelCost(w->target + (t * M + m) * 3, w->target_w[t * M + m]), huber.get(),
                    px(t, m));
            }
        if (n_unknown == 0)
            return GELOS_OK;

        for (size_t m = 0; m < M; m++) {
            for (size_t t = 0; t + 2 < T && w->w_d2 > 0; t++) {
                int any = 0, ok = 1;
                for (size_t q = 0; q < 3; q++) {
                    ok &= st(t + q, m) != CS_ABSENT;
                    any |= st(t + q, m) == CS_UNKNOWN;
                }
                if (ok && any)
                    problem.AddResidualBlock(new DiffCost<3>(w->w_d2), nullptr, px(t, m),
                                             px(t + 1, m), px(t + 2, m));
            }
            for (size_t t = 0; t + 3 < T && w->w_d3 > 0; t++) {
                int any = 0, ok = 1;
                for (size_t q = 0; q < 4; q++) {
                    ok &= st(t + q, m) != CS_ABSENT;
                    any |= st(t + q, m) == CS_UNKNOWN;
                }
                if (ok && any)
                    problem.AddResidualBlock(new DiffCost<4>(w->w_d3), nullptr, px(t, m),
                                             px(t + 1, m), px(t + 2, m), px(t + 3, m));
            }
        }
        for (size_t k = 0; k < w->n_pairs; k++) {
            const cs_pair *pr = &w->pairs[k];
            if (pr->a >= M || pr->b >= M || pr->a == pr->b)
                continue;
            for (size_t t = 0; t < T; t++) {
                uint8_t sa = st(t, pr->a), sb = st(t, pr->b);
                if (sa == CS_ABSENT || sb == CS_ABSENT)
                    continue;
                if (sa != CS_UNKNOWN && sb != CS_UNKNOWN)
                    continue;
                problem.AddResidualBlock(new PairCost(pr->lo, pr->hi, pr->weight), nullptr,
                                         px(t, pr->a), px(t, pr->b));
            }
        }
        // Observed context is data, not unknown.
        for (size_t t = 0; t < T; t++)
            for (size_t m = 0; m < M; m++)
                if (st(t, m) == CS_FIXED && problem.HasParameterBlock(px(t, m)))
                    problem.SetParameterBlockConstant(px(t, m));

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

        ceres::Solver::Summary sum;
        ceres::Solve(so, &problem, &sum);
        w->iterations = (int)sum.iterations.size();
        w->initial_cost = sum.initial_cost;
        w->final_cost = sum.final_cost;
        if (!sum.IsSolutionUsable()) {
            set_err(err, n, sum.message.c_str());
            return GELOS_ERR_DEPENDENCY;
        }
        for (size_t t = 0; t < T; t++)
            for (size_t m = 0; m < M; m++)
                if (st(t, m) == CS_UNKNOWN) {
                    const double *v = px(t, m);
                    if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) {
                        set_err(err, n, "the solver returned a non-finite value");
                        return GELOS_ERR_NUMERIC;
                    }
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
