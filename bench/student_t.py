"""Student-t 95 % intervals for the bench scripts, without SciPy (not on every machine here)."""
import math, statistics

# 0.975 quantiles for 1..10 degrees of freedom, as gsl_cdf_tdist_Pinv(0.975, df) gives them.
T975 = [12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281]


def interval(values):
    """Mean and the half-width of its 95 % Student-t interval (NaN for one value; df above 10 uses 10's)."""
    m = statistics.mean(values)
    if len(values) < 2:
        return m, float('nan')
    return m, T975[min(len(values) - 2, len(T975) - 1)] * statistics.stdev(values) / math.sqrt(len(values))
