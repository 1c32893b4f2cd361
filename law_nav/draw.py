"""Pictures of SAIL worlds, routes, attention and training (matplotlib, Agg, no display needed).

Every picture is a ``matplotlib.figure.Figure`` built without pyplot (no global state, no window,
whatever the backend setting); ``save`` renders it with Agg into a PNG of ``int(figsize * DPI)`` pixels.

- ``route_figure``: the world, halls coloured by their floor pattern and named, wall paintings drawn
  as small fish / butterfly / tower shapes on the hall sides, items as labelled dots; one panel per
  route (gold and predicted side by side), start, end and goal marked.
- ``attention_figure``: Figure 3 of the paper, one heat map per sentence: the words (x) by the
  decisions (y, labelled with the action taken), the ensemble's mean attention weights.
- ``learning_curves_figure``: training loss and validation accuracy per epoch, one column per fold,
  one line per member, from ``train.jsonl`` logs.
"""
import textwrap
from dataclasses import dataclass, field

from matplotlib import patheffects
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.image import imsave
from matplotlib.path import Path as MarkerPath
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import Affine2D, ScaledTranslation

from law_nav_sim import palette
from law_nav_sim.world import STEP

DPI = 110
CELL = 0.9                  # inches per SAIL cell in route pictures
DARK_FLOORS = ('blue', 'brick', 'wood', 'grass')        # their names are written in white
ROUTE_COLOUR, GOAL_COLOUR = '#111111', '#d4145a'
COMPASS, COMPASS_COLOUR = (22, -20), '#39424e'   # its centre, in points from the map's top right
GOAL_ZORDER = 6             # the lowest of a route's artists: the world's above it are drawn after it
LANE = 0.15                 # cells between a hall's middle and a route along it


def _shape(points):
    return MarkerPath(points + [points[0]], [MarkerPath.MOVETO] + [MarkerPath.LINETO] * (len(points) - 1)
                      + [MarkerPath.CLOSEPOLY])


WALL_MARKERS = {            # wall paintings, as little pictures of themselves
    'fish': _shape([(1, 0), (0.45, 0.45), (-0.25, 0.35), (-0.6, 0.05), (-1, 0.5), (-1, -0.5),
                    (-0.6, -0.05), (-0.25, -0.35), (0.45, -0.45)]),
    'butterfly': _shape([(0, 0.15), (-0.9, 1), (-1, 0.1), (-0.6, -0.9), (0, -0.2), (0.6, -0.9),
                         (1, 0.1), (0.9, 1)]),
    'tower': _shape([(-0.45, -1), (0.45, -1), (0.35, 0.45), (0.55, 0.45), (0.55, 1), (0.3, 1), (0.3, 0.75),
                     (0.1, 0.75), (0.1, 1), (-0.1, 1), (-0.1, 0.75), (-0.3, 0.75), (-0.3, 1), (-0.55, 1),
                     (-0.55, 0.45), (-0.35, 0.45)]),
}


@dataclass
class Panel:
    """One map panel: a title, a route (poses, start first) and the goal pose, any may be missing."""

    title: str
    poses: list = field(default_factory=list)
    goal: tuple = None
    colour: str = ROUTE_COLOUR
    moves: str = ''             # the route's moves in words, written under the panel


def say_moves(moves):
    """Moves in words, repeats counted: ['right', 'forward', 'forward'] -> 'right, forward x2'."""
    out = []
    for m in moves:
        if out and out[-1][0] == m:
            out[-1][1] += 1
        else:
            out.append([m, 1])
    return ', '.join(m if n == 1 else f'{m} x{n}' for m, n in out) or 'no move'


def _extent(world):
    xs, ys = [x for x, _ in world.items], [y for _, y in world.items]
    return min(xs), max(xs), min(ys), max(ys)


def draw_world(ax, world):
    """Draw ``world`` on ``ax``: halls coloured and named by floor, wall paintings, items."""
    x0, x1, y0, y1 = _extent(world)
    for pair, hall in sorted(world.halls.items(), key=lambda kv: sorted(kv[0])):
        (ax_, ay), (bx, by) = sorted(pair)
        colour = palette.FLOOR_COLOURS.get(hall.floor, '#dddddd')
        ax.plot([ax_, bx], [ay, by], color=colour, lw=11, solid_capstyle='butt', zorder=1)
        mx, my = (ax_ + bx) / 2, (ay + by) / 2
        vertical = ax_ == bx
        ax.text(mx - 0.2 if not vertical else mx, my if not vertical else my - 0.2, hall.floor,
                rotation=90 if vertical else 0, ha='center', va='center', fontsize=6.5, zorder=2,
                color='white' if hall.floor in DARK_FLOORS else 'black')
        marker = WALL_MARKERS.get(hall.wall)
        if marker is not None:   # the hall's wall painting, beside it, past the floor's name
            px, py = (mx + 0.28, my - 0.3) if not vertical else (mx + 0.3, my + 0.28)
            ax.plot(px, py, marker=marker, ms=10, color='#39424e', mec='white', mew=0.5, ls='none',
                    zorder=2)
    for (x, y), item in world.items.items():
        if item:
            ax.plot(x, y, 'o', ms=8, color='white', mec='black', mew=1.3, zorder=4)
            ax.text(x + 0.1, y - 0.24, item, fontsize=8, weight='bold', ha='left', va='bottom', zorder=9,
                    bbox=dict(boxstyle='round,pad=0.12', fc='white', ec='none', alpha=0.8))
        else:
            ax.plot(x, y, 'o', ms=4, color='#444444', zorder=4)
    draw_compass(ax)
    ax.set_xlim(x0 - 0.6, x1 + 0.6)
    ax.set_ylim(y1 + 0.6, y0 - 0.6)    # y grows downward, as in the corpus
    ax.set_aspect('equal')
    ax.set_xticks(range(x0, x1 + 1))
    ax.set_yticks(range(y0, y1 + 1))
    ax.tick_params(labelsize=7, length=0)
    for spine in ax.spines.values():
        spine.set_visible(False)


def draw_compass(ax):
    """A compass beside the map's top right corner: N up (heading 0), E right (90), S, W."""
    points = Affine2D().scale(1 / 72) + ax.figure.dpi_scale_trans + ScaledTranslation(1, 1, ax.transAxes)
    (cx, cy), arm, letter = COMPASS, 7, 13   # points: from the corner, the arms, the letters
    for (dx, dy), name in zip(((0, 1), (1, 0), (0, -1), (-1, 0)), 'NESW'):
        north = name == 'N'
        ax.plot([cx, cx + dx * arm], [cy, cy + dy * arm], transform=points, clip_on=False,
                color=COMPASS_COLOUR, lw=2.2 if north else 1.0, solid_capstyle='butt')
        ax.text(cx + dx * letter, cy + dy * letter, name, transform=points, clip_on=False, ha='center',
                va='center', fontsize=7.5 if north else 6.5, weight='bold' if north else 'normal',
                color=COMPASS_COLOUR)


def _heading_arrows(ax, pose, colour, length=0.32):
    """The arrow of the pose's heading (none for an unknown one), as a list of artists."""
    if pose[2] not in STEP:
        return []
    dx, dy = STEP[pose[2]]
    return [ax.annotate('', xy=(pose[0] + dx * length, pose[1] + dy * length), xytext=(pose[0], pose[1]),
                        arrowprops=dict(arrowstyle='-|>', color=colour, lw=2.2, mutation_scale=14),
                        zorder=8)]


def draw_route(ax, poses, colour=ROUTE_COLOUR):
    """Draw a route: its halls with arrows in the walking direction, start and end with headings.

    Return the artists drawn.
    """
    halo = [patheffects.withStroke(linewidth=4.5, foreground='white')]
    cells = [tuple(p[:2]) for p in poses]
    drawn = []
    for a, b in ((a, b) for a, b in zip(cells, cells[1:]) if a != b):
        dx, dy = b[0] - a[0], b[1] - a[1]
        off = (-dy * LANE, dx * LANE)     # keep to the right of the hall, so its floor name shows
        drawn.append(ax.annotate('', xy=(b[0] + off[0], b[1] + off[1]), xytext=(a[0] + off[0], a[1] + off[1]),
                                 zorder=7, arrowprops=dict(arrowstyle='-|>', color=colour, lw=2.0,
                                                           mutation_scale=13, shrinkA=3, shrinkB=5,
                                                           path_effects=halo)))
    start, end = poses[0], poses[-1]
    drawn += ax.plot(*start[:2], 'o', ms=13, mfc='none', mec=colour, mew=2.2, zorder=8)
    drawn += _heading_arrows(ax, start, colour)
    drawn.append(ax.text(start[0] - 0.14, start[1] + 0.16, 'start', fontsize=8, ha='right', va='top',
                         color=colour, zorder=9,
                         bbox=dict(boxstyle='round,pad=0.12', fc='white', ec='none', alpha=0.85)))
    drawn += ax.plot(*end[:2], 's', ms=11, mfc='none', mec=colour, mew=2.2, zorder=8)
    drawn += _heading_arrows(ax, end, colour)
    drawn.append(ax.text(end[0] + 0.14, end[1] + 0.16, 'end', fontsize=8, ha='left', va='top', color=colour,
                         zorder=9, bbox=dict(boxstyle='round,pad=0.12', fc='white', ec='none', alpha=0.85)))
    return drawn


def draw_goal(ax, goal):
    """Mark the gold final cell with a ring and 'goal'; return the artists drawn."""
    return ax.plot(goal[0], goal[1], 'o', ms=22, mfc='none', mec=GOAL_COLOUR, mew=2.0, ls='none',
                   zorder=GOAL_ZORDER) + \
        [ax.text(goal[0] - 0.26, goal[1] - 0.2, 'goal', fontsize=8, weight='bold', color=GOAL_COLOUR,
                 ha='right', va='bottom', zorder=9,
                 bbox=dict(boxstyle='round,pad=0.12', fc='white', ec='none', alpha=0.85))]


def _wrap(text, panels):
    return textwrap.wrap(text, 95 * panels // 2 + 30) if text else []


def route_figsize(world, panels, text=''):
    """The (width, height) in inches of ``route_figure(world, panels, text=text)``."""
    x0, x1, y0, y1 = _extent(world)
    width = max(panels * (x1 - x0 + 1.5) * CELL + 0.3, 6.0)
    lines = len(_wrap(text, panels)) + 3 + 620 // int(width * 17)   # text, title, moves, caption
    return round(width, 2), round((y1 - y0 + 1.2) * CELL + 0.9 + 0.17 * lines, 2)


def _world_axes(fig, world, n):
    """``n`` map axes side by side on ``fig`` (a Figure or SubFigure), ``world`` drawn on each.

    The caption goes under them.
    """
    axes = fig.subplots(1, n, squeeze=False)[0]
    for ax in axes:
        draw_world(ax, world)
    caption = ('Halls are coloured by their floor, whose name is written on each hall. Wall paintings are '
               'drawn as little fish, butterflies and towers beside their hall; labelled white dots are '
               'items, small dots empty intersections. Arrows show the route (keeping to the right of the '
               'hall) and the heading at start and end; x grows right, y grows down, north is up.')
    width = fig.get_size_inches()[0] if isinstance(fig, Figure) else fig.figure.get_size_inches()[0]
    fig.supxlabel('\n'.join(textwrap.wrap(caption, int(width * 17))), fontsize=7, color='#333333')
    return axes


def _moves_per_line(width, panels):
    """Characters per line of the moves under each of ``panels`` map panels in ``width`` inches."""
    return int(width * 16 / panels)


def _show_routes(fig, axes, panels, title, text, suptitle=None):
    """Each ``Panel`` on its map axes: goal, route, title and moves; ``title`` and ``text`` above.

    They go into ``suptitle`` if given (the figure's title Text: it keeps the place the layout gave
    it). Return (the route and goal artists, the text artists whose words change with the panels).
    """
    drawn, words = [], []
    for ax, panel in zip(axes, panels):
        if panel.goal is not None:
            drawn += draw_goal(ax, panel.goal)
        if panel.poses:
            drawn += draw_route(ax, panel.poses, panel.colour)
        per_line = _moves_per_line(fig.get_size_inches()[0], len(panels)) if isinstance(fig, Figure) else 60
        words += [ax.set_title(panel.title, fontsize=10, weight='bold'),
                  ax.set_xlabel('\n'.join(textwrap.wrap(panel.moves, per_line)), fontsize=7.5)]
    lines = _wrap(text, len(panels))
    head = title + ('\n' + '\n'.join(f'"{line}' if i == 0 else line for i, line in enumerate(lines)) + '"'
                    if lines else '')
    if suptitle is not None:
        suptitle.set_text(head)
        words.append(suptitle)
    elif head:
        words.append(fig.suptitle(head, fontsize=9))
    return drawn, words


def draw_routes(fig, world, panels, title='', text=''):
    """Draw one map panel per ``Panel`` on ``fig`` (a Figure or SubFigure), ``title`` and ``text`` above."""
    _show_routes(fig, _world_axes(fig, world, len(panels)), panels, title, text)


def route_figure(world, panels, title='', text=''):
    """The world with one panel per ``Panel``: a Figure of ``route_figsize`` inches."""
    fig = Figure(figsize=route_figsize(world, len(panels), text), dpi=DPI, layout='constrained')
    draw_routes(fig, world, panels, title, text)
    return fig


class RouteSheet:
    """Many route pictures of one world, all of one size, each drawn on the world drawn once.

    ``longest`` is (panels, title, text) as long as any the sheet will show (the moves of each panel
    too): the figure is laid out once for them, then its world without routes and words is kept as
    a background. ``save`` puts one picture's routes, goals and words on that background and
    writes the PNG, of the size ``route_figure`` gives ``longest``.
    """

    def __init__(self, world, longest):
        """Draw the world and lay the figure out for ``longest``."""
        panels, title, text = longest
        self.fig = Figure(figsize=route_figsize(world, len(panels), text), dpi=DPI, layout='constrained')
        self.canvas = FigureCanvasAgg(self.fig)
        self.axes = _world_axes(self.fig, world, len(panels))
        self.above = [a for ax in self.axes for a in ax.get_children() if a.get_zorder() >= GOAL_ZORDER]
        self.suptitle = self.fig.suptitle('', fontsize=9)
        drawn, self.words = _show_routes(self.fig, self.axes, panels, title, text, self.suptitle)
        self.canvas.draw()                       # lays the figure out
        self.fig.set_layout_engine('none')       # and keeps that layout
        for artist in drawn:
            artist.remove()
        for artist in self.words + self.above:   # the item labels are drawn over the routes
            artist.set_visible(False)
        self.canvas.draw()
        self.background = self.canvas.copy_from_bbox(self.fig.bbox)
        for artist in self.words + self.above:
            artist.set_visible(True)

    def save(self, path, panels, title='', text=''):
        """Write the picture of ``panels`` (as many as ``longest`` had) to ``path``; return its size."""
        self.canvas.restore_region(self.background)
        drawn, words = _show_routes(self.fig, self.axes, panels, title, text, self.suptitle)
        for artist in sorted(self.above + drawn, key=lambda a: a.get_zorder()) + words:   # as draw() orders
            self.fig.draw_artist(artist)
        imsave(path, self.canvas.buffer_rgba(), dpi=DPI)
        for artist in drawn:
            artist.remove()
        return self.canvas.get_width_height()


def longest(world, routes):
    """The (panels, title, text) that a ``RouteSheet`` for all of ``routes`` is laid out for.

    ``routes`` are (panels, title, text), as many panels each; the result has as many lines as the
    longest of them, line for line: its text, and the title and moves of each panel.
    """
    n = len(routes[0][0])
    per_line = _moves_per_line(route_figsize(world, n)[0], n)
    panels = [Panel(max((r[0][i].title for r in routes), key=len),
                    moves=max((r[0][i].moves for r in routes), key=lambda m: len(textwrap.wrap(m, per_line))))
              for i in range(n)]
    return (panels, max((r[1] for r in routes), key=len),
            max((r[2] for r in routes), key=lambda t: len(_wrap(t, n))))


def save_routes(pictures):
    """Write route pictures: ``pictures`` is [(path, (world, panels, title, text))].

    One ``RouteSheet`` draws every picture of a world with as many panels, each picture on the world
    drawn once, so a thousand take minutes, not hours. Yield each path with its (width, height) in
    pixels as it is written.
    """
    groups = {}
    for _, (world, panels, title, text) in pictures:
        groups.setdefault((world.name, len(panels)), (world, []))[1].append((panels, title, text))
    sheets = {}
    for path, (world, panels, title, text) in pictures:
        key = (world.name, len(panels))
        if key not in sheets:
            sheets[key] = RouteSheet(world, longest(*groups[key]))
        yield path, sheets[key].save(path, panels, title, text)


def attention_figsize(segments):
    """The (width, height) in inches of ``attention_figure(segments)``."""
    shown = [s for s in segments if s.attention is not None and s.decisions]
    width = max(6.0, 2.4 + 0.36 * max((len(s.words) for s in shown), default=1))
    return round(width, 2), round(1.25 + sum(0.24 * len(s.decisions) + 1.25 for s in shown), 2)


def draw_attention(fig, segments, title=''):
    """One heat map per sentence on ``fig``: words by decisions, each row the attention at that decision."""
    shown = [s for s in segments if s.attention is not None and s.decisions]
    if not shown:
        fig.suptitle((title + '\n' if title else '') + '(no decisions to show)', fontsize=9)
        return
    rows = [len(s.decisions) for s in shown]
    axes = fig.subplots(len(shown), 1, squeeze=False, height_ratios=[r + 4.5 for r in rows])[:, 0]
    top = max(float(s.attention.max()) for s in shown)
    image = None
    for i, (ax, s) in enumerate(zip(axes, shown)):
        image = ax.imshow(s.attention.numpy(), cmap='Blues', vmin=0, vmax=top, aspect='auto',
                          interpolation='nearest')
        ax.set_xticks(range(len(s.words)), s.words, rotation=55, ha='right', rotation_mode='anchor',
                      fontsize=8)
        ax.set_yticks(range(len(s.decisions)), [f'{t + 1} {a}' for t, a in enumerate(s.decisions)],
                      fontsize=7.5)
        ax.tick_params(length=0)
        ax.set_title(f'sentence {i + 1}: which words the model attends to at each decision', fontsize=8.5,
                     loc='left')
    bar = fig.colorbar(image, ax=list(axes), location='bottom', shrink=0.6, aspect=40)   # under them: the
    bar.set_label('attention weight (mean over the ensemble)', fontsize=8)     # label has the width it needs
    bar.ax.tick_params(labelsize=7)
    if title:
        fig.suptitle(title, fontsize=9)


def attention_figure(segments, title=''):
    """Figure 3: a Figure of ``attention_figsize`` inches."""
    fig = Figure(figsize=attention_figsize(segments), dpi=DPI, layout='constrained')
    draw_attention(fig, segments, title)
    return fig


def explain_figure(world, panels, segments, title='', text=''):
    """The route panels above the heat maps, in one Figure (``law-nav explain``)."""
    (w1, h1), (w2, h2) = route_figsize(world, len(panels), text), attention_figsize(segments)
    fig = Figure(figsize=(max(w1, w2), round(h1 + h2, 2)), dpi=DPI, layout='constrained')
    top, bottom = fig.subfigures(2, 1, height_ratios=[h1, h2])
    draw_routes(top, world, panels, title, text)
    draw_attention(bottom, segments, 'Where the model looks: one heat map per sentence')
    return fig


def learning_curves_figure(logs, title=''):
    """``logs`` is {fold name: [train.jsonl records]}: loss (top) and validation accuracy (bottom)."""
    names = list(logs)
    fig = Figure(figsize=(round(max(6.0, 3.6 * len(names)), 2), 5.6), dpi=DPI, layout='constrained')
    axes = fig.subplots(2, len(names), squeeze=False)
    for j, name in enumerate(names):
        records = logs[name]
        epochs = [r['epoch'] for r in records]
        loss_ax, acc_ax = axes[0, j], axes[1, j]
        if records and 'loss_members' in records[0]:
            for m in range(len(records[0]['loss_members'])):
                loss_ax.plot(epochs, [r['loss_members'][m] for r in records], lw=0.8, alpha=0.6)
        loss_ax.plot(epochs, [r['loss'] for r in records], color='black', lw=2, label='mean of members')
        members = len(records[0]['valid_accuracy_members']) if records else 0
        for m in range(members):
            accuracy = [100 * r['valid_accuracy_members'][m] for r in records]
            line, = acc_ax.plot(epochs, accuracy, lw=0.8, alpha=0.7)
            best = max(range(len(accuracy)), key=lambda t: (accuracy[t], -t))   # the epoch kept
            acc_ax.plot(epochs[best], accuracy[best], 'o', ms=4, color=line.get_color())
        acc_ax.plot(epochs, [100 * r['valid_accuracy'] for r in records], color='black', lw=2,
                    label='mean of members')
        loss_ax.set_title(f'{name} ({members} members)', fontsize=9)
        loss_ax.set_ylabel('training loss (NLL per step)', fontsize=8)
        acc_ax.set_ylabel('selection-set accuracy (%)', fontsize=8)
        acc_ax.set_xlabel('epoch', fontsize=8)
        for ax in (loss_ax, acc_ax):
            ax.xaxis.set_major_locator(MaxNLocator(integer=True))
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc='best')
    if title:
        fig.suptitle(title, fontsize=9)
    return fig


def save(fig, path):
    """Write ``fig`` as a PNG at ``path`` (Agg renderer); return its (width, height) in pixels."""
    FigureCanvasAgg(fig).print_png(path)
    w, h = fig.get_size_inches() * fig.dpi
    return int(w), int(h)            # Agg's canvas drops the fraction of a pixel
