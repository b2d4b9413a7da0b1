#!/usr/bin/env python3
# Regenerates tests/bad_input/cases/*.json and tests/bad_input/cases.json: each case is the valid
# scene base.json with one thing wrong (or a CLI invocation), the expected exit code and message
# fragments. Run it after changing base.json or adding a case here, then run the test
# (ctest -R bad_input). Usage: python3 tests/bad_input/make_cases.py
import copy, json, os
root = os.path.dirname(os.path.abspath(__file__))
base_text = open(f'{root}/base.json').read()
base = json.loads(base_text)
cases = []
for old in os.listdir(f'{root}/cases'):
    os.remove(f'{root}/cases/{old}')
VAL = ['--config', '{case}', '--validate']

def write(name, text):
    open(f'{root}/cases/{name}.json', 'w').write(text)

def case(name, mutate=None, msg=None, args=VAL, text=None, title=None, **extra):
    cfg = copy.deepcopy(base)
    if text is None and mutate is not None:
        r = mutate(cfg)
        if r is not None:
            cfg = r
        if title and isinstance(cfg, dict):
            cfg['title'] = title
        text = json.dumps(cfg, indent=2, ensure_ascii=False) + '\n'
    if text is not None:
        write(name, text)
    e = {'name': name, 'args': args, 'expect_exit': 2,
         'expect_message': msg}
    e.update(extra)
    cases.append(e)

# ---- malformed JSON ------------------------------------------------------------------------
lines = base_text.split('\n')
assert lines[2].strip() == '"units": "mm-N-MPa",'
t = lines.copy(); t[2] = t[2].rstrip(',')
case('malformed_missing_comma', text='\n'.join(t), msg='{case}:4:3: malformed JSON: syntax error while parsing object - unexpected string literal')
trunc = base_text[:base_text.index('"specimen"') + 14]
L = trunc.count('\n') + 1; C = len(trunc.split('\n')[-1]) + 1
case('malformed_truncated', text=trunc, msg=f'{{case}}:{L}:{C}: malformed JSON: syntax error while parsing object key - unexpected end of input')
t = base_text.replace('"radius": 0.125', '"radius": .125')
ln = t[:t.index('.125')].count('\n') + 1; col = t.index('.125') - t.rfind('\n', 0, t.index('.125'))
case('malformed_leading_dot', text=t, msg=f'{{case}}:{ln}:{col}: malformed JSON')
t = base_text.replace('"vtk_every": 0,', '"vtk_every": 0,,')
ln = t[:t.index(',,')].count('\n') + 1; col = t.index(',,') + 1 - t.rfind('\n', 0, t.index(',,')) 
case('malformed_double_comma', text=t, msg=f"{{case}}:{ln}:{col}: malformed JSON: syntax error while parsing object key - unexpected ','")
case('malformed_empty_file', text='', msg='{case}:1:1: malformed JSON')
open(f'{root}/cases/malformed_invalid_utf8.json', 'wb').write(base_text.replace('"bad-input base scene"', '"bad-input BAD scene"').encode().replace(b'BAD', b'\xff\xfe'))
case('malformed_invalid_utf8', msg='{case}:2:23: malformed JSON: syntax error while parsing value - invalid string: ill-formed UTF-8 byte')
t = base_text.replace('"radius": 0.125', '"radius": 1e400')
case('number_overflow', text=t, msg="{case}:4:26: malformed JSON: number overflow parsing '1e400'")
t = base_text.replace('"radius": 0.125 }', '"radius": 0.125, "radius": 0.25 }')
case('duplicate_key', text=t, msg='{case}: lattice.radius: the key appears twice in the same object')
t = base_text.replace('"boundary": [', '"boundary": [ { "name": "left", "name": "again", "region": { "face": "y-" } },', 1)
case('duplicate_key_at_depth', text=t, msg='{case}: boundary[0].name: the key appears twice in the same object')
t = base_text.replace('"title": "bad-input base scene"', '"title": ' + '[' * 300 + ']' * 300)
case('deep_nesting', text=t, msg='{case}: nesting deeper than 100 levels')
case('top_level_array', text='[1, 2, 3]\n', msg='{case}: top level: expected an object, got an array')

# ---- unknown / misspelt keys ---------------------------------------------------------------
def f(c): c['solverr'] = c.pop('solver')
case('unknown_key_top', f, '{case}: solverr: unknown key')
def f(c): c['materials']['IM7']['failure']['Xtt'] = 2326
case('unknown_key_failure', f, '{case}: materials.IM7.failure.Xtt: unknown key')
def f(c): c['materials']['IM7']['failure']['Xtt'] = c['materials']['IM7']['failure'].pop('Xt')
case('misspelt_key_failure', f, '{case}: materials.IM7.failure.Xt: expected a positive number, got nothing (the key is missing; is "Xtt" a misspelling of it?)')
def f(c): c['boundary'][1]['region'] = {'facee': 'x+'}
case('unknown_key_region', f, '{case}: boundary[1].region.facee: unknown key')
def f(c): c['boundary'][1]['region'] = {'box': [[3.8, 0, 0], [4, 2, 1]], 'layer': 1}
case('unknown_key_region_box', f, '{case}: boundary[1].region.layer: unknown key')
def f(c):
    mat = c['materials']['IM7']; mat['E_1'] = mat.pop('E1')
case('misspelt_material_constant', f, '{case}: materials.IM7.E1: expected a positive number, got nothing (the key is missing; is "E_1" a misspelling of it?)')
def f(c): c['boundary'][1]['displacment'] = c['boundary'][1].pop('displacement')
case('unknown_key_group', f, '{case}: boundary[1].displacment: unknown key')
def f(c): c['laminate']['interface'] = {'failure': {'criterion': 'strength', 'Zt': 60, 'S13': 90, 'Xt': 1}}
case('unknown_key_interface', f, '{case}: laminate.interface.failure.Xt: unknown key')
def f(c): del c['lattice']
case('missing_lattice', f, '{case}: lattice: expected an object, got nothing (the key is missing)')

# ---- wrong types and ranges ----------------------------------------------------------------
def f(c): c['specimen']['length'] = '4.0'
case('wrong_type_string_for_number', f, '{case}: specimen.length: expected a number, got the string "4.0"')
def f(c): c['lattice']['surface_correction'] = 'yes'
case('lattice_surface_correction_not_boolean', f, '{case}: lattice.surface_correction: expected one of "off", "twin", "mirror" (or true = "twin", false = "off"), got the string "yes"')
def f(c): c['lattice']['surface_correction'] = 'Mirror'
case('lattice_surface_correction_unknown_rule', f, '{case}: lattice.surface_correction: expected one of "off", "twin", "mirror" (or true = "twin", false = "off"), got the string "Mirror"')
def f(c): c['lattice']['surface_correction'] = 1
case('lattice_surface_correction_number', f, '{case}: lattice.surface_correction: expected one of "off", "twin", "mirror" (or true = "twin", false = "off"), got 1')
def f(c): c['lattice'] = 0.125
case('wrong_type_number_for_object', f, '{case}: lattice: expected an object, got 0.125')
def f(c): c['laminate']['plies'][0]['angle'] = None
case('wrong_type_null', f, '{case}: laminate.plies[0].angle: expected a number, got null')
def f(c): c['units'] = 'imperial'
case('units_unknown', f, '{case}: units: expected one of "SI", "mm-N-MPa", got the string "imperial"')
def f(c): c['lattice']['radius'] = -0.125
case('radius_negative', f, '{case}: lattice.radius: expected a positive number, got -0.125')
def f(c): c['lattice']['radius'] = 0
case('radius_zero', f, '{case}: lattice.radius: expected a positive number, got 0')
def f(c): c['lattice']['radius'] = 0.5
case('radius_too_large_for_ply', f, '{case}: laminate.plies[0].thickness = 0.5 is thinner than one particle layer (spacing 2R = 1)')
def f(c): c['laminate']['plies'][1]['thickness'] = 0.6
case('thickness_not_multiple', f, '{case}: laminate.plies[1].thickness = 0.6 is not a whole number of particle spacings 2R = 0.25')
def f(c): c['specimen']['length'] = 4.1
case('length_not_multiple', f, '{case}: specimen.length = 4.1 is not a whole number of particle spacings 2R = 0.25')
def f(c): c['specimen']['width'] = 2.125
case('width_not_multiple', f, '{case}: specimen.width = 2.125 is not a whole number of particle spacings')
def f(c): c['lattice']['radius'] = 1e-9
case('lattice_too_many_spacings', f, '{case}: specimen.length = 4 is 2e+09 particle spacings')
def f(c): c['lattice']['radius'] = 5e-324
case('radius_denormal', f, '{case}: specimen.length = 4 is inf particle spacings')
def f(c): c['lattice']['radius'] = 1e-6
case('lattice_sites_overflow', f, '{case}: lattice.radius: the lattice would have 1e+18 sites (2000000 x 1000000 x 500000), far more than any lattice that fits in memory')
def f(c):
    for p in c['laminate']['plies']: p['thickness'] = 2e8
case('laminate_too_thick', f, '{case}: laminate.plies: the laminate is 1600000000 particle layers thick')
def f(c):
    c['lattice']['radius'] = 1e-4
case('lattice_too_many_particles', f, '{case}: lattice.radius: the scene needs about')
def f(c):
    c['lattice']['radius'] = 0.01
    c['specimen'].update(length=100.0, width=60.0)
    for p in c['laminate']['plies']: p['thickness'] = 0.04
case('memory_exceeds_machine', f, ['{case}: lattice.radius: the scene needs about ', ' MiB for 60000000 particles but only ', ' MiB are available'],
     max_seconds=5, skip_if_memory_suffices_for_sites=60000000)
def f(c): c['loading']['increments'] = 0
case('increments_zero', f, '{case}: loading.increments: expected an integer in [1, 100000000], got 0')
def f(c): c['loading']['increments'] = 2.5
case('increments_fraction', f, '{case}: loading.increments: expected an integer in [1, 100000000], got 2.5')
def f(c): c['solver']['method'] = 'newton'
# The list of names comes from config/solver_method.hpp (tests/solver/test_solver.cpp checks all).
case('solver_method_unknown', f, ['{case}: solver.method: expected one of "adr", ', 'got the string "newton"'])
def f(c): c['solver']['tolerance'] = -1e-6
case('tolerance_negative', f, '{case}: solver.tolerance: expected a positive number, got -1e-06')
def f(c): c['solver']['tolerance'] = 1
case('tolerance_one', f, '{case}: solver.tolerance: expected a relative tolerance below 1 (e.g. 1e-6), got 1')
def f(c): c['solver']['cascade_tolerance'] = 1e-7
case('cascade_tolerance_below_tolerance', f, '{case}: solver.cascade_tolerance: expected a relative tolerance in [solver.tolerance, 1) (e.g. 1e-4), got 1e-07')
def f(c): c['solver']['max_iterations'] = 0
case('max_iterations_zero', f, '{case}: solver.max_iterations: expected an integer in [1, ')
def f(c): c['failure'] = {'enabled': True, 'scatter': 0.6}
case('failure_scatter_too_large', f, '{case}: failure.scatter: expected a coefficient of variation in [0, 0.5), got 0.6')
def f(c): c['output']['fields'] = ['displacement', 'strain']
case('output_field_unknown', f, '{case}: output.fields[1]: expected one of "displacement", "damage", "damage_by_family", "ply", "stress", got the string "strain"')
def f(c): c['output']['vtk_every'] = -1
case('output_vtk_every_negative', f, '{case}: output.vtk_every: expected an integer in [0, 100000000], got -1')

# ---- materials and plies -------------------------------------------------------------------
def f(c): c['materials'] = {}
case('materials_empty', f, '{case}: materials: expected at least one material')
def f(c): c['laminate']['plies'][1]['material'] = 'IM8'
case('unknown_material', f, '{case}: laminate.plies[1].material: expected the name of a material defined in "materials" ("IM7"), got the string "IM8"')
def f(c): c['laminate']['plies'] = []
case('plies_empty', f, '{case}: laminate.plies: expected a non-empty array of plies, got an empty array')
def f(c):
    c['laminate']['plies'] = [{'material': 'IM7', 'angle': 0, 'thickness': 0.25}] * 256
    c['specimen'].update(length=1.0, width=1.0)
case('too_many_plies', f, '{case}: laminate.plies: at most 255 plies are supported')
def f(c):
    mat = c['materials']['IM7']
    mat.update(E1=9080, E2=9080, E3=9080, G12=3500, G13=3500, G23=3500, nu12=0.9)
case('stiffness_not_positive_definite', f, '{case}: materials."IM7": stiffness matrix is not positive definite: ')
def f(c):
    c['materials']['IM7'] = {'E': 70000, 'nu': 0.5}
case('isotropic_nu_half', f, "{case}: materials.IM7.nu: expected a Poisson's ratio in (-1, 0.5), got 0.5")
def f(c): c['materials']['IM7']['E'] = 70000
case('isotropic_and_orthotropic', f, '{case}: materials.IM7: give either "E" and "nu" (isotropic) or the nine orthotropic constants, not both')
def f(c): c['materials']['IM7'].update(E2=6000, E3=6000, G23=2300)  # G23 = E2/(2(1+nu23)) < G12/2
case('unstable_ply_G23', f, ['{case}: materials."IM7" (used by laminate.plies[0]): k3 = ', 'G23 > G12/2'])
def f(c): c['laminate']['plies'][1]['angle'] = 45
case('angle_45', f, '{case}: laminate.plies[1].angle = 45: only 0° and 90° plies are supported so far')
def f(c): c['failure'] = {'enabled': True, 'no_fail': {'face': 'x-'}}
case('failure_no_fail_not_array', f, '{case}: failure.no_fail: expected an array of regions')
def f(c): c['failure'] = {'enabled': True, 'no_fail': [{'face': 'x-', 'layer': 2}]}
case('failure_no_fail_unknown_key', f, '{case}: failure.no_fail[0].layer: unknown key')
def f(c): c['failure'] = {'enabled': True, 'no_fail': [{'face': 'x-'}, {'box': [[50, 50, 50], [60, 60, 60]]}]}
case('failure_no_fail_empty', f, 'failure.no_fail[1]: selects no particle')
def f(c): c['materials']['IM7']['failure']['criterion'] = 'tsai-wu'
case('failure_criterion_unknown', f, '{case}: materials.IM7.failure.criterion: expected one of "strength", "energy", "stretch", got the string "tsai-wu"')

# ---- cut-outs ------------------------------------------------------------------------------
def f(c): c['specimen']['cutouts'] = [{'type': 'hole', 'center': [2.0, 1.0], 'radius': 0.3}, {'type': 'hole', 'center': [2.4, 1.0], 'radius': 0.3}]
case('holes_overlap', f, '{case}: specimen.cutouts[1]: the hole overlaps specimen.cutouts[0]')
case('holes_overlap_run', None, '{tests}/cases/holes_overlap.json: specimen.cutouts[1]: the hole overlaps specimen.cutouts[0]',
     args=['--config', '{tests}/cases/holes_overlap.json', '--quiet', '--output', '{tmp}/out'])
def f(c): c['specimen']['cutouts'] = [{'type': 'hole', 'center': [6.0, 1.0], 'radius': 0.3}]
case('hole_outside', f, '{case}: specimen.cutouts[0].center: the hole centre lies outside the specimen')
def f(c): c['specimen']['cutouts'] = [{'type': 'hole', 'center': [2.0, 1.0], 'radius': 10}]
case('hole_cuts_specimen_apart', f, '{case}: specimen.cutouts[0].radius: the hole would cut the specimen apart')
def f(c): c['specimen']['cutouts'] = [{'type': 'hole', 'center': [2.0, 1.0], 'radius': 0}]
case('hole_radius_zero', f, '{case}: specimen.cutouts[0].radius: expected a positive number, got 0')
def f(c): c['specimen']['cutouts'] = [{'type': 'hole', 'radius': 0.3}]  # found by tools/fuzz: said "expected a value"
case('hole_center_missing', f, '{case}: specimen.cutouts[0].center: expected an array of 2 numbers, got nothing (the key is missing)')
def f(c): c['specimen']['cutouts'] = [{'type': 'notch', 'from': [0, 1.0], 'to': [5.0, 1.0]}]
case('notch_outside', f, '{case}: specimen.cutouts[0].to: the notch ends outside the specimen')
def f(c): c['specimen']['cutouts'] = [{'type': 'notch', 'from': [1, 1.0], 'to': [1, 1.0]}]
case('notch_zero_length', f, '{case}: specimen.cutouts[0].to: expected an end point different from "from"')
def f(c): c['specimen']['cutouts'] = [{'type': 'notch', 'from': [2, 0], 'to': [2, 2.0], 'z': 0.5}]
case('notch_z_not_a_range', f, '{case}: specimen.cutouts[0].z: expected an array of 2 numbers, got 0.5')
def f(c): c['specimen']['cutouts'] = [{'type': 'notch', 'from': [2, 0], 'to': [2, 2.0], 'z': [0.5, 'top']}]
case('notch_z_not_numbers', f, '{case}: specimen.cutouts[0].z: expected an array of 2 numbers')
def f(c): c['specimen']['cutouts'] = [{'type': 'notch', 'from': [2, 0], 'to': [2, 2.0], 'z': [1.0, 0.5]}]
case('notch_z_reversed', f, '{case}: specimen.cutouts[0].z: expected [z0, z1] with z0 < z1')
def f(c): c['specimen']['cutouts'] = [{'type': 'notch', 'from': [2, 0], 'to': [2, 2.0], 'z': [0.5, 0.5]}]
case('notch_z_empty', f, '{case}: specimen.cutouts[0].z: expected [z0, z1] with z0 < z1')
def f(c): c['specimen']['cutouts'] = [{'type': 'notch', 'from': [2, 0], 'to': [2, 2.0], 'z': [0.5, 1.5]}]
case('notch_z_outside', f, '{case}: specimen.cutouts[0].z: expected a range inside the laminate [0, 1] (the thickness), got [0.5, 1.5]')
def f(c): c['specimen']['cutouts'] = [{'type': 'notch', 'from': [2, 0], 'to': [2, 2.0], 'z': [-0.25, 0.5]}]
case('notch_z_below', f, '{case}: specimen.cutouts[0].z: expected a range inside the laminate [0, 1] (the thickness), got [-0.25, 0.5]')
def f(c): c['specimen']['cutouts'] = [{'type': 'slot', 'center': [2, 1], 'radius': 0.2}]
case('cutout_type_unknown', f, '{case}: specimen.cutouts[0].type: expected one of "hole", "notch", "delamination", got the string "slot"')
def f(c): c['specimen']['cutouts'] = [{'type': 'delamination', 'z': 0.3, 'from': [0, 0], 'to': [2.0, 2.0]}]
case('delamination_not_between_layers', f, '{case}: specimen.cutouts[0].z: expected a plane between two particle layers')
def f(c): c['specimen']['cutouts'] = [{'type': 'delamination', 'z': 0.5, 'from': [0, 0], 'to': [2.0, 0]}]
case('delamination_zero_area', f, '{case}: specimen.cutouts[0].to: expected the opposite corner of a rectangle of non-zero area')

# ---- boundary groups -----------------------------------------------------------------------
def f(c): c['boundary'][1]['region'] = {'box': [[10, 10, 10], [11, 11, 11]]}
case('empty_region_outside', f, '{case}: boundary[1].region (group "right"): selects no particle')
def f(c): c['boundary'][1]['region'] = {'box': [[0.2, 0, 0], [0.3, 2, 1]]}
case('empty_region_between_sites', f, '{case}: boundary[1].region (group "right"): selects no particle')
def f(c): c['boundary'][1]['region'] = {'box': [[4, 0, 0], [3.8, 2, 1]]}
case('region_box_inverted', f, '{case}: boundary[1].region.box: expected a first corner below the second in every coordinate')
def f(c): c['boundary'][0]['region'] = {'face': 'x'}
case('region_face_unknown', f, '{case}: boundary[0].region.face: expected one of "x-", "x+", "y-", "y+", "z-", "z+", got the string "x"')
def f(c): c['boundary'][0]['region'] = {'face': 'x-', 'layers': 0}
case('region_layers_zero', f, '{case}: boundary[0].region.layers: expected an integer in [1, 1000000], got 0')
def f(c): c['boundary'][0]['region'] = {'face': 'x-', 'box': [[0, 0, 0], [1, 1, 1]]}
case('region_face_and_box', f, '{case}: boundary[0].region: a region needs exactly one of "face" or "box"')
def f(c): c['boundary'].insert(1, {'name': 'clamp', 'region': {'box': [[0, 0, 0], [0.25, 2, 1]]}, 'displacement': {'x': 0}})
case('groups_same_component', f, '{case}: boundary[1] (group "clamp"): component x of particle at (0.125, 0.125, 0.125) is already prescribed by group "left"')
def f(c): c['boundary'][1]['name'] = 'left'
case('duplicate_group_names', f, '{case}: boundary[1].name: expected a name not used by another group ("left" is boundary[0] already)')
def f(c): c['boundary'][1]['name'] = 'right end'
case('group_name_with_space', f, '{case}: boundary[1].name: expected a non-empty name without spaces, commas or quotes')
def f(c): c['boundary'][1]['displacement'] = {}
case('group_displacement_empty', f, '{case}: boundary[1].displacement: expected an object with at least one of "x", "y", "z", got an empty object')
def f(c): c['boundary'][1]['displacement'] = {'x': 0.004, 'w': 1}
case('group_displacement_unknown_component', f, '{case}: boundary[1].displacement.w: unknown key')
def f(c): c['boundary'][0]['fix'] = ['x', 'w']
case('fix_unknown_component', f, '{case}: boundary[0].fix[1]: expected one of "x", "y", "z", got the string "w"')
def f(c): c['boundary'][0]['fix'] = []
case('fix_empty', f, '{case}: boundary[0].fix: expected a non-empty array of components')
def f(c): c['boundary'][0]['fix'] = ['x', 'y', 'x']
case('fix_component_twice', f, '{case}: boundary[0].fix: expected each component prescribed once per group (component x is given twice)')
def f(c): c['boundary'][1]['fix'] = ['x']
case('fix_and_displacement_same_component', f, '{case}: boundary[1].displacement.x: expected each component prescribed once per group (component x is given twice)')
def f(c): del c['boundary']
case('boundary_missing', f, '{case}: boundary: expected a non-empty array of boundary groups, got nothing')

# ---- files and output directory ------------------------------------------------------------
case('missing_config_file', None, '{tmp}/no-such-config.json: cannot open the config file (no such file)', args=['--config', '{tmp}/no-such-config.json', '--validate'])
case('config_is_directory', None, '{tmp}: is a directory, not a config file', args=['--config', '{tmp}', '--validate'])
case('output_under_a_file', None, "--output: cannot create directory '{base}/out': Not a directory", args=['--config', '{base}', '--quiet', '--output', '{base}/out'])
case('output_under_a_file_validate', None, "--output: cannot create directory '{base}/out': '{base}' is not a directory", args=['--config', '{base}', '--validate', '--output', '{base}/out'])
case('output_in_proc', None, "--output: cannot create directory '/proc/lpm-dr-bad-input/out'", args=['--config', '{base}', '--quiet', '--output', '/proc/lpm-dr-bad-input/out'])
def f(c): c['output']['directory'] = '/dev/null/out'
case('output_directory_config_under_a_file', f, "{case}: output.directory: cannot create directory '/dev/null/out'", args=['--config', '{case}', '--quiet'])
def f(c): c['output']['directory'] = ''
case('output_directory_empty', f, '{case}: output.directory: expected a non-empty directory path')

# ---- command line --------------------------------------------------------------------------
case('cli_unknown_flag', None, ['command line: Option ', 'frobnicate', ' does not exist (see lpm-dr --help)'], args=['--config', '{base}', '--frobnicate'])
case('cli_threads_zero', None, "command line: --threads expects a whole number from 1 to 4096, got '0'", args=['--config', '{base}', '--validate', '--threads', '0'])
case('cli_threads_abc', None, "command line: --threads expects a whole number from 1 to 4096, got 'abc'", args=['--config', '{base}', '--validate', '--threads', 'abc'])
case('cli_threads_negative', None, "command line: --threads expects a whole number from 1 to 4096, got '-3'", args=['--config', '{base}', '--validate', '--threads', '-3'])
case('cli_threads_huge', None, "command line: --threads expects a whole number from 1 to 4096, got '99999999999'", args=['--config', '{base}', '--validate', '--threads', '99999999999'])
case('cli_threads_missing_value', None, ['command line: Option ', 'threads', ' is missing an argument'], args=['--config', '{base}', '--validate', '--threads'])
case('cli_missing_config', None, 'command line: --config FILE is required', args=['--validate'])
case('cli_config_missing_value', None, ['command line: Option ', 'config', ' is missing an argument'], args=['--config'])
case('cli_positional_argument', None, "command line: unexpected argument 'extra'", args=['--config', '{base}', '--validate', 'extra'])

names = [c['name'] for c in cases]
assert len(names) == len(set(names))
manifest = {'comment': 'Bad-input cases run by tests/bad_input/test_bad_input.cpp. args: lpm-dr arguments; {case} = '
            'tests/bad_input/cases/<name>.json, {base} = tests/bad_input/base.json (a valid scene), {tests} = '
            'tests/bad_input, {tmp} = a fresh temporary directory. expect_message: a fragment (or a list of fragments) '
            'that stderr must contain, with the same substitutions. Optional: max_seconds (default 30), '
            'skip_if_memory_suffices_for_sites (skip when the machine could actually hold that many particles).',
            'cases': cases}
open(f'{root}/cases.json', 'w').write(json.dumps(manifest, indent=2, ensure_ascii=False) + '\n')
print(len(cases), 'cases')
