// The physics-free Runge-Kutta stepper, driven from Python (used by the order-of-accuracy test).
#include <algorithm>

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "relsph/error.hpp"
#include "relsph/integrator.hpp"

namespace py = pybind11;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

void register_integrator(py::module_& m) {
  m.def(
      "integrate_ode",
      [](const std::string& method, const py::function& rhs, const Array& y0, double t0, double t1, long n_steps) {
        if (n_steps <= 0) throw relsph::Error("integrate_ode: n_steps must be > 0");
        relsph::RungeKutta rk(relsph::parse_rk_method(method));
        std::vector<double> y(y0.data(), y0.data() + y0.size());
        const double dt = (t1 - t0) / static_cast<double>(n_steps);
        auto f = [&](double t, const double* state, double* dydt) {
          py::array_t<double> arg(static_cast<py::ssize_t>(y.size()));
          std::copy(state, state + y.size(), arg.mutable_data());
          Array out = rhs(t, arg).cast<Array>();
          if (static_cast<std::size_t>(out.size()) != y.size())
            throw relsph::Error("integrate_ode: rhs returned the wrong number of values");
          std::copy(out.data(), out.data() + y.size(), dydt);
        };
        double t = t0;
        for (long i = 0; i < n_steps; ++i) {
          rk.step(t, y, f, [&](double) { return dt; });
          t = t0 + static_cast<double>(i + 1) * dt;
        }
        py::array_t<double> result(static_cast<py::ssize_t>(y.size()));
        std::copy(y.begin(), y.end(), result.mutable_data());
        return result;
      },
      py::arg("method"), py::arg("rhs"), py::arg("y0"), py::arg("t0"), py::arg("t1"), py::arg("n_steps"),
      "Integrate dy/dt = rhs(t, y) from t0 to t1 in n_steps equal steps with rk2, rk3 or rk4.");
}
