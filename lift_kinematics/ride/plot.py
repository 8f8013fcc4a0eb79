"""The ride-quality plot: per run, the z acceleration raw and on the motion channel, the speed.

One panel a run (its primary source: the accelerometer where there is one): the vertical
acceleration with gravity removed (m/s^2) as sampled and through the 10 Hz motion filter,
the speed (m/s, right axis), the boundaries B0..B3 dashed and the non-constant-acceleration
regions shaded.
"""

PANEL_HEIGHT = 3.0  # inches a run
WIDTH = 10.0


def draw(plots):
    """Return a matplotlib Figure of ``plots``: [(run dict, {source: series or None}), ...]."""
    from matplotlib.figure import Figure  # no pyplot: no global state, no GUI backend

    panels = [(run, series[run['source']]) for run, series in plots
              if series.get(run['source']) is not None]
    figure = Figure(figsize=(WIDTH, PANEL_HEIGHT * max(1, len(panels))), layout='constrained')
    if not panels:
        figure.text(0.5, 0.5, 'no complete run to draw', ha='center')
        return figure
    axes = figure.subplots(len(panels), 1, squeeze=False)[:, 0]
    for axis, (run, series) in zip(axes, panels):
        t = series['t']
        axis.plot(t, series['raw'], color='0.6', linewidth=0.6, label='z acceleration (raw)')
        axis.plot(t, series['filtered'], color='tab:blue', linewidth=1.2,
                  label='z acceleration, 10 Hz motion channel')
        axis.fill_between(t, 0, 1, where=series['non_constant'], color='tab:orange',
                          alpha=0.12, transform=axis.get_xaxis_transform(),
                          label='non-constant acceleration')
        for name, instant in run['boundaries'].items():
            axis.axvline(instant, color='k', linestyle='--', linewidth=0.7)
            axis.annotate(name, (instant, 1.0), xycoords=('data', 'axes fraction'),
                          ha='center', va='bottom', fontsize=8)
        axis.set_ylabel('a [m/s²]')
        axis.grid(True, alpha=0.3)
        speed = axis.twinx()
        speed.plot(series['speed_t'], series['speed'], color='tab:green', linewidth=1.0,
                   label='speed')
        speed.set_ylabel('speed [m/s]', color='tab:green')
        jerk = run['max_jerk']
        axis.set_title(f'run {run["run"]} ({run["direction"]}, {run["source"]}): max '
                       f'acceleration {run["max_acceleration"]:.3g} m/s², max jerk '
                       + (f'{jerk:.3g} m/s³' if jerk is not None else '-'), fontsize=9)
        handles = axis.get_legend_handles_labels()
        more = speed.get_legend_handles_labels()
        axis.legend(handles[0] + more[0], handles[1] + more[1], loc='lower left', fontsize=7)
    axes[-1].set_xlabel('t [s] (the recording\'s clock)')
    return figure
