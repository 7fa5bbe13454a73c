"""Teach by showing more, in a real browser over the symbolic workcell
(``web_fake_server.py``): the study's tasks 4, 6, 7 and 8 done the show way, as one
user's session in one served workcell (the module's server).

Task 1's ``move`` is taught (base1 C -> B); task 4: ``move`` shown once more (cube1 onto
base1) from its page, which lists what changed in plain words; either demonstration's
motion can be chosen, undo (the list's and the editor's) and redo step over the
refinement. Task 6: ``claw_move`` taught with the claw (roof1 C -> M); task 7: shown once
more (roof1 onto cube1), so ``?to`` may be a block, and the page asks about the hand-made
condition it contradicts. Task 8: the house's goal shown, not typed (blocks set by
hand, in the lists and on the top-view map), the rows proposed and accepted, planned with
both grippers, executed, the goal seen. The clicks of each show path are counted
(docs/study-tasks.md).
"""

from __future__ import annotations

import re

import pytest
from test_web_browser import (
    Clicks,
    Server,
    above,
    jog,
    new_problem,
    no_message,
    plan,
    ready,
    teach_move,
)


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    """One symbolic GUI server for this module's browser tests; stopped (exit 0) after."""
    server = Server(tmp_path_factory.mktemp("show"), "task1", symbolic=True)
    yield server
    assert server.stop() == 0


def test_study_tasks_4_to_8_the_show_way(browser, served):
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    page.set_default_timeout(60_000)
    ui = Clicks(page)
    page.goto(served.url)
    ready(page)
    ui.fill("#domain-title", "Study shown")
    ui.click("#create-domain button[type=submit]")
    page.wait_for_url(re.compile(r"/domains/\d+/actions$"))
    ready(page)
    teach_move(ui, "base1", shots=False)  # task 1
    clicks = {"task 4": show_move_again(ui)}
    clicks["task 6"] = teach_claw_move(ui)
    clicks["task 7"] = show_claw_move_again(ui)
    clicks["task 8"] = show_the_house(ui)
    # The show paths stay short (docs/study-tasks.md gives the counts of one run).
    bounds = {"task 4": 22, "task 6": 24, "task 7": 22, "task 8": 10}
    assert all(clicks[t] <= bounds[t] for t in bounds), clicks
    print(f"clicks and choices of the show paths: {clicks}")
    page.close()


def demonstrate(ui: Clicks, block: str, onto: str, grip: tuple[str, str]):
    """Start, the gripper above ``block`` and down onto it, save, grip, up, above
    ``onto`` and down, save, release (the jog buttons, as a user does)."""
    page = ui.page
    ui.click("#start-demo")
    page.wait_for_selector("#demo-controls:not([hidden])")
    above(ui, block)
    jog(ui, "0.1", "z-")
    ui.click("#save-pose")
    ui.click(f"[data-grip='{grip[0]}']")
    page.wait_for_selector("#demo-steps li:nth-child(2)")
    jog(ui, "0.1", "z+")
    above(ui, onto)
    jog(ui, "0.05", "z-")
    ui.click("#save-pose")
    ui.click(f"[data-grip='{grip[1]}']")
    page.wait_for_selector("#demo-steps li:nth-child(4)")


def set_table(ui: Clicks, scene: str, seen: str):
    """Load ``scene`` on the table and detect; ``seen`` is a block it shows."""
    page = ui.page
    ui.select("#scene", scene)
    ui.click("#reset-scene")
    page.wait_for_function("!document.querySelector('#reset-scene').disabled")
    ui.click("#detect")
    page.wait_for_selector(f"#landmarks li:has-text('{seen}')")


def show_again(ui: Clicks, action: str, scene: str, block: str, onto: str,
               grip: tuple[str, str]) -> int:
    """On ``action``'s page: Show it again, on ``scene``'s table; the clicks and choices
    from Show it again to Compare."""
    page = ui.page
    open_action(ui, action)
    page.wait_for_selector("#demonstrations li")
    before = ui.count
    ui.click("#show-it-again")
    page.wait_for_url(re.compile(r"/actions/new\?refine=\d+$"))
    ready(page)
    page.wait_for_selector(f"#s2:has-text('Show {action} again')")
    other = "left" if page.is_checked("input[name=arm][value=right]") else "right"
    assert page.is_disabled(f"input[name=arm][value={other}]")  # the action's arm only
    set_table(ui, scene, block)
    demonstrate(ui, block, onto, grip)
    ui.click("#finish-demo button[type=submit]")
    clicks = ui.count - before
    page.wait_for_url(re.compile(r"/actions/\d+$"))
    page.wait_for_selector("#changes li")
    no_message(page)
    return clicks


def open_action(ui: Clicks, action: str):
    page = ui.page
    ui.click("nav a:has-text('Actions')")
    ready(page)
    ui.click(f"#actions a[aria-label='Edit {action}']")
    ready(page)


def show_move_again(ui: Clicks) -> int:
    """Task 4: move shown once more, a cube onto a base; the showing undone from the list
    of what changed, redone; motion 2 chosen, then undo and redo over that."""
    page = ui.page
    clicks = show_again(ui, "move", "task4", "cube1", "base1", ("on", "off"))
    changes = page.inner_text("#changes")
    assert "?to may now be a BASE as well as a POSITION" in changes
    assert "you put CUBE1 on BASE1" in changes
    page.wait_for_selector("#signature:has-text('move(OBJECT, POSITION, ELEMENT)')")
    assert "CUBE1 from position C onto BASE1" in page.inner_text("#demonstrations")
    ui.click("#undo-refinement")  # one new version: one undo
    page.wait_for_selector("#signature:has-text('move(BASE, POSITION, POSITION)')")
    assert page.locator("#demonstrations li").count() == 1
    ui.click("#redo")
    page.wait_for_selector("#signature:has-text('move(OBJECT, POSITION, ELEMENT)')")
    page.reload()
    ready(page)
    ui.click("button[aria-label='Use the motion of demonstration 2']")
    page.wait_for_selector("#demonstrations li:nth-child(2):has-text('the motion it replays')")
    ui.click("#undo")  # the editor's undo: back to the first motion
    page.wait_for_selector("#version:has-text('shown again')")
    ui.click("#redo")  # to the newest version: motion 2 chosen
    page.wait_for_selector("#redo:disabled")
    return clicks


def teach_claw_move(ui: Clicks) -> int:
    """Task 6: a new action with the claw, roof1 from C onto M."""
    page = ui.page
    ui.click("nav a:has-text('Actions')")
    ready(page)
    before = ui.count
    ui.click("#new-action")
    ready(page)
    set_table(ui, "task6", "roof1")
    ui.click("input[name=arm][value=left]")
    demonstrate(ui, "roof1", "posm", ("close", "open"))
    ui.fill("#action-name", "claw_move")
    ui.click("#finish-demo button[type=submit]")
    clicks = ui.count - before
    page.wait_for_selector("#signature:has-text('claw_move(ROOF, POSITION, POSITION)')")
    no_message(page)
    return clicks


def show_claw_move_again(ui: Clicks) -> int:
    """Task 7: claw_move shown once more, the roof onto a cube: ?to may be a block. A
    condition the user added by hand that this showing contradicts ("?to is not thin":
    the cube is) stays, and the page asks; yes removes it."""
    page = ui.page
    open_action(ui, "claw_move")
    ui.select("#add-condition-pred", "thin")
    ui.select("#add-condition select[data-arg='0']", "?to")
    ui.click("#add-condition-neg")
    ui.click("#add-condition button[type=submit]")
    page.wait_for_selector("#preconditions code:text-is('(not (thin ?to))')")
    clicks = show_again(ui, "claw_move", "task7", "roof1", "cube1", ("close", "open"))
    assert "?to may now be a CUBE as well as a POSITION" in page.inner_text("#changes")
    page.wait_for_selector("#signature:has-text('claw_move(ROOF, POSITION, ELEMENT)')")
    question = page.inner_text("#questions")
    assert "by hand, but it did not hold when you put ROOF1 on CUBE1" in question, question
    assert page.locator("#preconditions code:text-is('(not (thin ?to))')").count() == 1
    with page.expect_navigation():  # the edit saved, the page shows the action anew
        ui.click("#questions button:has-text('Yes, change it')")
    ready(page)
    page.wait_for_selector("#preconditions li")
    assert page.locator("#preconditions code:text-is('(not (thin ?to))')").count() == 0
    return clicks


def show_the_house(ui: Clicks) -> int:
    """Task 8's goal shown on the table by hand, used, planned, executed, seen; the
    clicks and choices from Show the goal to Use this as the goal."""
    page = ui.page
    new_problem(ui, "task8", [], scene="task8")
    before = ui.count
    ui.click("#show-goal-start")
    page.wait_for_selector("#goal-use")
    ui.click("#goal-use")  # nothing moved yet: refused in words
    page.wait_for_selector("#message:has-text('no block is anywhere other than at the start')")
    for block, onto in (("cube1", "base1"), ("roof1", "cube1")):
        if block == "cube1":  # chosen in the lists
            ui.select("#goal-block", block)
            ui.select("#goal-onto", onto)
        else:  # or picked on the top-view map: the block, then where it goes
            for name in (block, onto):  # a click on its box (labels may lie over it)
                page.dispatch_event(f"#map [data-name='{name}']", "click")
                ui.count += 1
            assert page.input_value("#goal-block") == block
            assert page.input_value("#goal-onto") == onto
        ui.click("#goal-put")
        said = f"{block.upper()} is now on {onto.upper()}"
        page.wait_for_selector(f"#message:has-text('{said}')")
    ui.click("#goal-use")
    clicks = ui.count - before - 1  # (less the refused first try)
    page.wait_for_selector("#goal-proposed")
    ready(page)
    page.wait_for_selector("#goals li:has-text('ROOF1 is on CUBE1')")
    assert "CUBE1 is on BASE1" in page.inner_text("#goals")
    assert "CUBE1 is on position A" in page.inner_text("#init")  # the table is back
    steps = plan(ui)  # both rows, as proposed: the cup's move, then the claw's
    assert len(steps) == 2, steps
    assert "CUBE1" in steps[0] and "BASE1" in steps[0] and "suction" in steps[0]
    assert "ROOF1" in steps[1] and "CUBE1" in steps[1] and "claw" in steps[1]
    ui.click("#execute")
    page.wait_for_selector("#goal-result", timeout=120_000)
    assert "The goal is reached" in page.inner_text("#goal-result")
    check = page.inner_text("#check")
    assert "✓ CUBE1 is on BASE1" in check and "✓ ROOF1 is on CUBE1" in check
    return clicks
