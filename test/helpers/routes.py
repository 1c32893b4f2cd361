"""Routes through the demo world and the three corpus maps, with every pose and some views written
out by hand (read off the map files: demo.xml here, maps/chen_mooney/map-*.xml of the corpus).

They hold walls (a blocked ``forward``), dead ends and, between them, every kind of item. They are
checked against the sim's bookkeeping in this process and against a live sim over DDS.
"""


def halls(text):
    """'floor wall item, ...' (item '-' for none) -> the list of halls a view names; '' = a wall."""
    if not text:
        return {'blocked': True, 'halls': []}
    seen = [dict(zip(('floor', 'wall', 'item'), h.split())) for h in text.split(', ')]
    return {'blocked': False, 'halls': [{**h, 'item': '' if h['item'] == '-' else h['item']}
                                        for h in seen]}


def view(item, forward, left, right, behind):
    return {'item': item, 'forward': halls(forward), 'left': halls(left), 'right': halls(right),
            'behind': halls(behind)}


# (world, start, [(action, result, pose after it)], {step: view there}); step 0 is the start.
ROUTES = {
    'demo sofa to the gravel dead end': ('demo', (0, 0, 90), [
        ('forward', 'ok', (1, 0, 90)),
        ('right', 'ok', (1, 0, 180)),
        ('forward', 'ok', (1, 1, 180)),
        ('left', 'ok', (1, 1, 90)),
        ('forward', 'ok', (2, 1, 90)),
        ('forward', 'blocked', (2, 1, 90)),      # the dead end of the gravel hall
        ('left', 'ok', (2, 1, 0)),
        ('forward', 'blocked', (2, 1, 0)),
    ], {
        0: view('sofa', 'blue fish -, blue fish lamp, blue fish -', '',
                'brick tower -, brick tower hatrack', ''),
        3: view('chair', 'concrete butterfly -', 'gravel fish -', '', 'concrete butterfly -'),
        8: view('', '', 'gravel fish chair', '', ''),
    }),
    'demo east wall to the lamp': ('demo', (3, 2, 270), [
        ('right', 'ok', (3, 2, 0)),
        ('forward', 'ok', (3, 1, 0)),
        ('forward', 'ok', (3, 0, 0)),
        ('forward', 'blocked', (3, 0, 0)),
        ('left', 'ok', (3, 0, 270)),
        ('forward', 'ok', (2, 0, 270)),
    ], {
        0: view('', 'yellow fish barstool, wood butterfly -, wood butterfly hatrack', '',
                'grass tower easel, grass tower -', ''),
        2: view('easel', 'grass tower -', '', '', 'grass tower -'),
        6: view('lamp', 'blue fish -, blue fish sofa', '', '', 'blue fish -'),
    }),
    'demo round the outer halls back to the start': ('demo', (0, 0, 90), [
        ('forward', 'ok', (1, 0, 90)),
        ('right', 'ok', (1, 0, 180)),
        ('forward', 'ok', (1, 1, 180)),
        ('forward', 'ok', (1, 2, 180)),
        ('left', 'ok', (1, 2, 90)),
        ('forward', 'ok', (2, 2, 90)),
        ('forward', 'ok', (3, 2, 90)),
        ('left', 'ok', (3, 2, 0)),
        ('forward', 'ok', (3, 1, 0)),
        ('forward', 'ok', (3, 0, 0)),
        ('left', 'ok', (3, 0, 270)),
        ('forward', 'ok', (2, 0, 270)),
        ('forward', 'ok', (1, 0, 270)),
        ('forward', 'ok', (0, 0, 270)),
        ('forward', 'blocked', (0, 0, 270)),
        ('right', 'ok', (0, 0, 0)),
        ('forward', 'blocked', (0, 0, 0)),
        ('right', 'ok', (0, 0, 90)),             # the start again
    ], {
        7: view('', '', 'grass tower easel, grass tower -', '',
                'yellow fish barstool, wood butterfly -, wood butterfly hatrack'),
    }),
    'grid yellow hall to the concrete dead end': ('grid', (3, 5, 180), [
        ('forward', 'ok', (3, 6, 180)),
        ('forward', 'ok', (3, 7, 180)),
        ('forward', 'ok', (3, 8, 180)),
        ('forward', 'blocked', (3, 8, 180)),
        ('left', 'ok', (3, 8, 90)),
        ('forward', 'ok', (4, 8, 90)),
        ('forward', 'blocked', (4, 8, 90)),
        ('left', 'ok', (4, 8, 0)),
        ('forward', 'ok', (4, 7, 0)),
        ('forward', 'blocked', (4, 7, 0)),       # (4, 7) has one hall: a dead end
    ], {
        0: view('', 'yellow fish sofa, yellow fish -, yellow tower easel', '',
                'grass fish -, grass fish hatrack, grass fish -', ''),
        6: view('lamp', '', 'concrete tower -', '',
                'gravel tower easel, gravel tower -, gravel tower -, gravel butterfly barstool'),
        10: view('', '', '', '', 'concrete tower lamp'),
    }),
    'grid from the barstool round the sofa corner': ('grid', (0, 8, 0), [
        ('forward', 'ok', (0, 7, 0)),
        ('right', 'ok', (0, 7, 90)),
        ('forward', 'ok', (1, 7, 90)),
        ('left', 'ok', (1, 7, 0)),
        ('forward', 'ok', (1, 6, 0)),
        ('forward', 'ok', (1, 5, 0)),
        ('forward', 'blocked', (1, 5, 0)),
    ], {
        1: view('chair', 'blue fish -, blue fish -', '', 'wood fish lamp, wood tower -, wood tower -',
                'blue butterfly barstool, blue butterfly -, blue butterfly sofa, '
                'blue butterfly hatrack, blue butterfly -'),
        7: view('hatrack', '', 'grass fish -', 'grass fish -, grass fish -',
                'brick fish easel, brick fish lamp, brick tower -, brick butterfly -, '
                'brick butterfly chair'),
    }),
    'jelly flower hall to its dead end': ('jelly', (19, 18, 180), [
        ('forward', 'ok', (19, 19, 180)),
        ('forward', 'ok', (19, 20, 180)),
        ('forward', 'ok', (19, 21, 180)),
        ('forward', 'blocked', (19, 21, 180)),
        ('right', 'ok', (19, 21, 270)),
        ('forward', 'blocked', (19, 21, 270)),
    ], {
        0: view('', 'flower tower -, flower tower easel, flower tower -', 'blue tower -',
                'blue tower -, blue tower chair, blue fish -, blue fish hatrack, blue fish -', ''),
        6: view('', '', '', 'flower tower easel, flower tower -, flower tower -', ''),
    }),
    'jelly barstool to the sofas': ('jelly', (17, 17, 0), [
        ('forward', 'blocked', (17, 17, 0)),
        ('right', 'ok', (17, 17, 90)),
        ('forward', 'ok', (18, 17, 90)),
        ('forward', 'blocked', (18, 17, 90)),
        ('left', 'ok', (18, 17, 0)),
        ('forward', 'ok', (18, 16, 0)),
        ('forward', 'blocked', (18, 16, 0)),
    ], {
        0: view('barstool', '', 'gravel fish -, gravel fish -', 'gravel tower sofa',
                'concrete tower chair, concrete fish -'),
        7: view('sofa', '', 'brick tower -', 'brick tower -, brick butterfly -', 'concrete tower sofa'),
    }),
    'l wood hall to its east dead end': ('l', (23, 17, 180), [
        ('left', 'ok', (23, 17, 90)),
        ('forward', 'ok', (24, 17, 90)),
        ('forward', 'blocked', (24, 17, 90)),
        ('right', 'ok', (24, 17, 180)),
        ('forward', 'blocked', (24, 17, 180)),
    ], {
        0: view('', 'brick butterfly -, brick butterfly lamp, brick tower -, brick tower hatrack, '
                    'brick tower -, brick tower -, brick tower -',
                'wood butterfly -', 'wood butterfly sofa, wood butterfly hatrack', 'brick butterfly -'),
        5: view('', '', '', 'wood butterfly -, wood butterfly sofa, wood butterfly hatrack', ''),
    }),
    'l barstool up the yellow hall': ('l', (19, 24, 90), [
        ('forward', 'ok', (20, 24, 90)),
        ('forward', 'ok', (21, 24, 90)),
        ('forward', 'blocked', (21, 24, 90)),
        ('left', 'ok', (21, 24, 0)),
        ('forward', 'ok', (21, 23, 0)),
        ('forward', 'ok', (21, 22, 0)),
        ('forward', 'ok', (21, 21, 0)),
        ('forward', 'blocked', (21, 21, 0)),
    ], {
        0: view('barstool', 'concrete fish chair, concrete fish -', 'concrete fish -', '', ''),
        8: view('', '', 'flower fish -', 'flower fish -, flower tower hatrack, flower tower -',
                'yellow fish -, yellow fish -, yellow fish -'),
    }),
}
ITEMS_SEEN = {'hatrack', 'lamp', 'chair', 'sofa', 'barstool', 'easel'}


def end_of(world, pose, actions):
    """Where ``actions`` take a robot from ``pose`` in ``world`` (each step by the world's own rule)."""
    for action in actions:
        pose, _ = world.step(pose, action)
    return pose
