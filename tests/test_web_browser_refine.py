"""Show it again, in a real browser over the symbolic workcell (``web_fake_server.py``):
study task 4's second path. ``move`` is taught (base1 C -> B), then shown once more from
its page (cube1 onto base1 on task 4's table); the page lists what changed in plain
words, the motion of either demonstration can be chosen, and Undo steps back."""

from __future__ import annotations

import re

from test_web_browser import Clicks, Server, above, browser, jog, no_message, ready, teach_move  # noqa: F401


def test_task4_by_showing_move_again(browser, tmp_path):  # noqa: F811 (fixture)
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
        ui.click("#undo")  # the editor's undo: back to the first motion
        page.wait_for_selector("#version:has-text('shown again')")
        ui.click("#undo")
        page.wait_for_selector("#signature:has-text('move(BASE, POSITION, POSITION)')")
        page.close()
    finally:
        assert server.stop() == 0
