"""Teach by showing more, in a real browser over the symbolic workcell
(``web_fake_server.py``). Study task 4's second path: ``move`` is taught (base1 C -> B),
then shown once more from its page (cube1 onto base1 on task 4's table); the page lists
what changed in plain words, the motion of either demonstration can be chosen. Then
task 8's goal (the house) is shown, not typed: blocks set by hand, the goal rows
proposed; the cube's row planned, executed, its goal seen. Undo steps back over the refinement."""

from __future__ import annotations

import re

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


def test_task4_by_showing_move_again(browser, tmp_path):
    server = Server(tmp_path, "task1", symbolic=True)
    try:
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.set_default_timeout(60_000)
        ui = Clicks(page)
        page.goto(server.url)
        ready(page)
        ui.fill("#domain-title", "Task 4 shown")
        ui.click("#create-domain button[type=submit]")
        page.wait_for_url(re.compile(r"/domains/\d+/actions$"))
        ready(page)
        teach_move(ui, "base1", shots=False)
        page.reload()  # the action's own page
        ready(page)
        page.wait_for_selector("#demonstrations li")
        before = ui.count
        ui.click("#show-it-again")
        page.wait_for_url(re.compile(r"/actions/new\?refine=\d+$"))
        ready(page)
        page.wait_for_selector("#s2:has-text('Show move again')")
        assert page.is_disabled("input[name=arm][value=left]")
        ui.select("#scene", "task4")
        ui.click("#reset-scene")
        page.wait_for_function("!document.querySelector('#reset-scene').disabled")
        ui.click("#detect")
        page.wait_for_selector("#landmarks li:has-text('cube1')")
        ui.click("#start-demo")
        page.wait_for_selector("#demo-controls:not([hidden])")
        above(ui, "cube1")
        jog(ui, "0.1", "z-")
        ui.click("#save-pose")
        ui.click("[data-grip='on']")
        page.wait_for_selector("#demo-steps li:nth-child(2)")
        jog(ui, "0.1", "z+")
        above(ui, "base1")
        jog(ui, "0.05", "z-")
        ui.click("#save-pose")
        ui.click("[data-grip='off']")
        page.wait_for_selector("#demo-steps li:nth-child(4)")
        ui.click("#finish-demo button[type=submit]")
        shown_again = ui.count - before  # the show path of task 4, in clicks and choices
        page.wait_for_url(re.compile(r"/actions/\d+$"))
        page.wait_for_selector("#changes li")
        no_message(page)
        changes = page.inner_text("#changes")
        assert "?to may now be a BASE as well as a POSITION" in changes
        assert "you put CUBE1 on BASE1" in changes
        page.wait_for_selector("#signature:has-text('move(OBJECT, POSITION, ELEMENT)')")
        assert "CUBE1 from position C onto BASE1" in page.inner_text("#demonstrations")
        ui.click("button[aria-label='Use the motion of demonstration 2']")
        page.wait_for_selector("#demonstrations li:nth-child(2):has-text('the motion it replays')")
        action_url = page.url
        house = show_the_house(ui)
        # The show paths stay short (docs/study-tasks.md gives the counts of one run).
        assert shown_again <= 22 and house <= 10, (shown_again, house)
        page.goto(action_url)
        ready(page)
        ui.click("#undo")  # the editor's undo: back to the first motion
        page.wait_for_selector("#version:has-text('shown again')")
        ui.click("#undo")
        page.wait_for_selector("#signature:has-text('move(BASE, POSITION, POSITION)')")
        page.close()
    finally:
        assert server.stop() == 0


def show_the_house(ui: Clicks):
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
        said = f"{block.rstrip('1').upper()} {block} is now on {onto.rstrip('1').upper()} {onto}"
        page.wait_for_selector(f"#message:has-text('{said}')")
    ui.click("#goal-use")
    clicks = ui.count - before - 1  # (less the refused first try)
    page.wait_for_selector("#goal-proposed")
    ready(page)
    page.wait_for_selector("#goals li:has-text('ROOF1 is on CUBE1')")
    assert "CUBE1 is on BASE1" in page.inner_text("#goals")
    assert "CUBE1 is on position A" in page.inner_text("#init")  # the table is back
    # Only move (the suction cup) is taught here, and the cup cannot hold a ROOF: the roof's
    # row is removed as a typed one would be (tests/test_workcell_refine.py builds the
    # whole house with claw_move too).
    ui.click("button[aria-label='Remove goal: ROOF1 is on CUBE1']")
    page.wait_for_selector("#goals li:has-text('ROOF1 is on CUBE1')", state="detached")
    steps = plan(ui)
    assert len(steps) == 1 and "CUBE1" in steps[0] and "BASE1" in steps[0]
    ui.click("#execute")
    page.wait_for_selector("#goal-result", timeout=120_000)
    assert "The goal is reached" in page.inner_text("#goal-result")
    return clicks
