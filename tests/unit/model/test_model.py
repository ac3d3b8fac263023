"""Model loading and the Virtual Manipulator (Eq. 1)."""
from __future__ import annotations

import numpy as np
import pytest

from rs_helpers import PAPER_MJCF, MjOracle, compile_xml, random_chain, wrap, write
from rsplan.core.errors import ModelError
from rsplan.planar.kinds import make_kinematics
from rsplan.planar.kinematics import forward
from rsplan.planar.chain import chain_from_mjmodel, load_chain, virtual_manipulator


def test_paper_vm():
    vm = virtual_manipulator(load_chain(PAPER_MJCF))
    np.testing.assert_allclose(vm.lengths, [10 / 7, 122 / 63, 122 / 63, 125 / 63], rtol=0, atol=1e-12)
    # a^_1, b^_1, a^_2, b^_2, a^_3, b^_3 as printed after Table 2.
    a = np.hypot(*vm.a_hat[1:].T)
    b = np.hypot(*vm.b_hat.T)
    np.testing.assert_allclose(a, [20 / 21, 61 / 63, 62 / 63], rtol=0, atol=1e-12)
    np.testing.assert_allclose(b, [10 / 7, 62 / 63, 61 / 63, 1.0], rtol=0, atol=1e-12)
    # All along the body x axes, as in Fig. 4.
    np.testing.assert_allclose(vm.vectors[:, 1], 0, atol=1e-15)
    assert np.all(vm.vectors[:, 0] > 0)


def test_vm_matches_eq1_written_out():
    """Eq. 1 with the coefficients of the derivation (Eq. 58-59), from the chain's raw vectors."""
    rng = np.random.default_rng(5)
    for _ in range(10):
        rc = random_chain(rng)
        ch = chain_from_mjmodel(compile_xml(rc.xml))
        m = ch.masses
        M = m.sum()
        vm = virtual_manipulator(ch)
        np.testing.assert_allclose(vm.vectors[0], m[0] / M * ch.b[0], atol=1e-14)
        for k in range(1, ch.n + 1):
            want = m[:k].sum() / M * ch.a[k] + m[:k + 1].sum() / M * ch.b[k]
            np.testing.assert_allclose(vm.vectors[k], want, atol=1e-14)
        # The last coefficient of b^_n is 1: the end-effector vector is not scaled.
        np.testing.assert_allclose(vm.b_hat[-1], ch.b[-1], atol=1e-15)


def test_paper_chain_fields():
    ch = load_chain(PAPER_MJCF)
    assert ch.n == 3 and ch.base_kind == "free"
    assert ch.body_names == ("base", "link1", "link2", "link3")
    assert ch.joint_names == ("joint1", "joint2", "joint3")
    np.testing.assert_array_equal(ch.signs, [1, 1, 1])
    np.testing.assert_allclose(ch.masses, [600, 10, 10, 10])
    np.testing.assert_allclose(ch.inertias, [900, 5 / 12, 11.25, 10 / 3], rtol=1e-15)
    np.testing.assert_allclose(ch.b[:, 0], [1.5, 62 / 61, 61 / 62, 1.0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(ch.a[1:, 0], [1.0, 1.0, 1.0], rtol=0, atol=1e-15)


# --- refusals -------------------------------------------------------------------------------

HEAD = ('<mujoco><compiler angle="radian" inertiafromgeom="false"/>'
        '<option gravity="0 0 0"/><worldbody>')
TAIL = "</worldbody></mujoco>"
INERT = '<inertial pos="0.5 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>'


def chain_xml(*, base_name="base", base_joints='<freejoint/>', j2='type="hinge" axis="0 0 1"',
              site='<site name="end_effector" pos="1 0 0"/>', extra_in_link1="", extra_world="",
              body2_quat="1 0 0 0", j3=None):
    link3 = ""
    if j3 is not None:
        link3 = f'<body name="l3" pos="1 0 0"><joint name="j3" {j3}/>{INERT}</body>'
        s2, s3 = "", site
    else:
        s2, s3 = site, ""
    link3 = link3.replace("</body>", s3 + "</body>") if link3 else ""
    return (HEAD + f'<body name="{base_name}">{base_joints}'
            '<inertial pos="0 0 0" mass="100" diaginertia="10 10 10"/>'
            f'<body name="l1" pos="1 0 0"><joint name="j1" type="hinge" axis="0 0 1"/>{INERT}'
            f'<body name="l2" pos="1 0 0" quat="{body2_quat}"><joint name="j2" {j2}/>{INERT}{s2}{link3}'
            f'</body>{extra_in_link1}</body></body>{extra_world}' + TAIL)


def test_chain_xml_template_is_valid(tmp_path):
    ch = load_chain(write(tmp_path, "ok.xml", chain_xml()))
    assert ch.n == 2
    ch = load_chain(write(tmp_path, "ok3.xml", chain_xml(j3='type="hinge" axis="0 0 -1"')))
    assert ch.n == 3 and list(ch.signs) == [1, 1, -1]


REFUSALS = {
    "slide_joint": (chain_xml(j2='type="slide" axis="1 0 0"'),
                    ["joint 2", "j2", "slide joint; only hinge joints are supported"]),
    "ball_joint": (chain_xml(j2='type="ball"'), ["joint 2", "ball", "only hinge joints"]),
    "axis_not_z": (chain_xml(j2='type="hinge" axis="0 1 0"'),
                   ["joint 2", "axis", "parallel to the base z axis"]),
    "axis_tilted": (chain_xml(j2='type="hinge" axis="0.1 0 1"'), ["joint 2", "axis"]),
    "joint3_slide": (chain_xml(j3='type="slide" axis="0 1 0"'), ["joint 3", "j3", "slide"]),
    "branching": (chain_xml(extra_in_link1=f'<body name="l2b" pos="0 1 0"><joint type="hinge" axis="0 0 1"/>'
                                           f'{INERT}</body>'), ["l1", "branches", "l2b", "serial"]),
    "no_site": (chain_xml(site=""), ["no site named 'end_effector'"]),
    "site_on_wrong_body": (chain_xml(site="", extra_in_link1='<site name="end_effector"/>'),
                           ["end_effector", "l1", "last body", "l2"]),
    "no_base_two_roots": (chain_xml(base_name="hub", extra_world=f'<body name="rock">{INERT}</body>'),
                          ["no body named 'base'", "2 bodies at the top", "[robot] base_body"]),
    # a second body on joints of its own is a second system (a body without one is the world's:
    # fused into it on reading, tests/e2e/test_world_target.py)
    "second_root": (chain_xml(extra_world=f'<body name="rock"><freejoint/>{INERT}</body>'),
                    ["rock", "one free-floating chain"]),
    "hinge_base": (chain_xml(base_joints='<joint type="hinge" axis="0 0 1"/>'), ["base", "hinge", "free joint"]),
    "planar_base_wrong_order": (chain_xml(base_joints='<joint type="slide" axis="0 1 0"/>'
                                                      '<joint type="slide" axis="1 0 0"/>'
                                                      '<joint type="hinge" axis="0 0 1"/>'),
                                ["planar base", "slide x, slide y and hinge +z"]),
    "out_of_plane_body": (chain_xml(body2_quat="0.9950041652780258 0.09983341664682815 0 0"),
                          ["l2", "rotated out of the plane"]),
    "one_link": (HEAD + '<body name="base"><freejoint/><inertial pos="0 0 0" mass="100" diaginertia="10 10 10"/>'
                 f'<body name="l1" pos="1 0 0"><joint type="hinge" axis="0 0 1"/>{INERT}'
                 '<site name="end_effector"/></body></body>' + TAIL, ["1 link", "at least 2"]),
    "link_offplane": (chain_xml(j2='type="hinge" axis="0 0 1" pos="0 0 0.2"'), ["joint 2", "off the plane"]),
}


def test_a_base_with_another_name_is_the_one_body_at_the_top(tmp_path):
    """Without a body named 'base', the base is the tree's one top-level body (rsplan.model.robot)."""
    ch = load_chain(write(tmp_path, "hub.xml", chain_xml(base_name="hub")))
    assert ch.body_names[0] == "hub" and ch.n == 2


def test_a_base_fixed_to_the_world_gets_a_free_joint_and_says_so(tmp_path):
    """A published arm's root has no joint (it is fixed to the world): the base gets a free
    joint, listed among the conversions, and the chain is the same as with one written in."""
    from rsplan.model.robot import load_robot

    fixed = load_robot(write(tmp_path, "fixed.xml", chain_xml(base_joints="")))
    assert any("free joint added to the base body 'base'" in c for c in fixed.conversions)
    a, b = load_chain(write(tmp_path, "fixed2.xml", chain_xml(base_joints=""))), load_chain(write(tmp_path, "free.xml",
                                                                                                  chain_xml()))
    assert a.joint_names == b.joint_names and np.allclose(a.masses, b.masses)


@pytest.mark.parametrize("case", sorted(REFUSALS))
def test_refusals_are_one_line_model_errors(tmp_path, case):
    xml, words = REFUSALS[case]
    path = write(tmp_path, f"{case}.xml", xml)
    compile_xml(xml)  # the MJCF itself is valid: the refusal is rsplan's
    with pytest.raises(ModelError) as ei:
        load_chain(path)
    msg = str(ei.value)
    assert "\n" not in msg, msg
    for w in words:
        assert w in msg, (w, msg)


def test_slide_joint_message_exactly():
    with pytest.raises(ModelError, match=r"^joint 2 \('j2'\) is a slide joint; only hinge joints are supported$"):
        chain_from_mjmodel(compile_xml(chain_xml(j2='type="slide" axis="1 0 0"')))


def test_missing_file(tmp_path):
    with pytest.raises(ModelError) as ei:
        load_chain(tmp_path / "nope.xml")
    msg = str(ei.value)
    assert "nope.xml" in msg and "does not exist" in msg and "\n" not in msg


@pytest.mark.parametrize("text", [
    "<mujoco><worldbody><body name='base'><bogus/></body></worldbody></mujoco>",
    "<mujoco><worldbody><body name='base'>",  # truncated XML
    "this is not xml at all",
])
def test_file_that_does_not_compile(tmp_path, text):
    path = write(tmp_path, "bad.xml", text)
    with pytest.raises(ModelError) as ei:
        load_chain(path)
    msg = str(ei.value)
    assert str(path) in msg and "does not compile" in msg and "\n" not in msg


# --- accepted variants ----------------------------------------------------------------------

PLANAR = ('<joint name="bx" type="slide" axis="1 0 0"/><joint name="by" type="slide" axis="0 1 0"/>'
          '<joint name="bz" type="hinge" axis="0 0 1"/>')


def test_planar_base_same_vm_as_free_base():
    text = PAPER_MJCF.read_text()
    assert '<freejoint name="base_free"/>' in text
    planar = text.replace('<freejoint name="base_free"/>', PLANAR)
    # The keyframe was written for the free joint's 7 numbers; drop it for the planar variant.
    planar = planar[:planar.index("<keyframe>")] + planar[planar.index("</keyframe>") + len("</keyframe>"):]
    free_ch = load_chain(PAPER_MJCF)
    pl_ch = chain_from_mjmodel(compile_xml(planar))
    assert free_ch.base_kind == "free" and pl_ch.base_kind == "planar"
    np.testing.assert_allclose(virtual_manipulator(pl_ch).vectors, virtual_manipulator(free_ch).vectors,
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(pl_ch.inertias, free_ch.inertias)
    kf, kp = make_kinematics(free_ch), make_kinematics(pl_ch)
    th = np.random.default_rng(0).uniform(-np.pi, np.pi, (50, 3))
    ps = np.random.default_rng(1).uniform(-np.pi, np.pi, 50)
    np.testing.assert_allclose(forward(kp, th, ps), forward(kf, th, ps), atol=1e-14)


@pytest.mark.parametrize("seed", range(6))
def test_planar_and_free_random_chains_agree(seed):
    """The same random chain with either base kind gives the same VM."""
    xml_free = random_chain(np.random.default_rng(seed), base="free").xml
    xml_pl = random_chain(np.random.default_rng(seed), base="planar").xml
    a = virtual_manipulator(chain_from_mjmodel(compile_xml(xml_free)))
    b = virtual_manipulator(chain_from_mjmodel(compile_xml(xml_pl)))
    np.testing.assert_allclose(a.vectors, b.vectors, atol=1e-14)


def test_link_vectors_off_the_x_axis_agree_with_mujoco():
    """Rotated body quats, centroids offset in y and joint anchors off the body origin: the
    loaded chain's forward kinematics must agree with MuJoCo's site pose."""
    xml = (HEAD + '<body name="base" quat="0.9238795325112867 0 0 0.3826834323650898"><freejoint/>'
           '<inertial pos="0.1 -0.3 0" mass="200" diaginertia="30 30 40"/>'
           '<body name="l1" pos="0.4 1.1 0" quat="0.7071067811865476 0 0 0.7071067811865476">'
           '<joint type="hinge" axis="0 0 1" pos="0.05 0.1 0"/>'
           '<inertial pos="0.2 0.6 0" mass="7" diaginertia="0.5 0.5 0.8"/>'
           '<body name="l2" pos="-0.3 1.0 0" quat="0.5 0 0 -0.8660254037844386">'
           '<joint type="hinge" axis="0 0 -1"/>'
           '<inertial pos="0 -0.8 0" quat="0.96 0 0 0.28" mass="4" diaginertia="0.2 0.3 0.4"/>'
           '<body name="l3" pos="0.7 -0.7 0"><joint type="hinge" axis="0 0 1" pos="0 0.2 0"/>'
           '<inertial pos="0.1 0.5 0" mass="3" diaginertia="0.1 0.1 0.1"/>'
           '<site name="end_effector" pos="0.3 0.9 0" quat="0.8 0 0 0.6"/>'
           '</body></body></body></body>' + TAIL)
    model = compile_xml(xml)
    ch = chain_from_mjmodel(model)
    assert np.any(np.abs(ch.link_vectors[:, 1]) > 0.1)  # genuinely off the x axes
    assert abs(ch.ee_offset) > 0.1
    kin = make_kinematics(ch)
    o = MjOracle(model)
    rng = np.random.default_rng(3)
    for _ in range(30):
        th = rng.uniform(-np.pi, np.pi, 3)
        psi0 = rng.uniform(-np.pi, np.pi)
        o.set_state(th, psi0)
        want = o.pose()
        got = forward(kin, th, psi0)
        np.testing.assert_allclose(got[:2], want[:2], atol=1e-12)
        assert abs(wrap(got[2] - want[2])) < 1e-12
