"""What the classroom, the ghost, the atlas and the teacher's page ask of a session (`Pupil`, `GhostOwner`,
`AtlasCommands`, `Desk`), answered by its page: a mix-in of `app.page.session.Session`."""

from __future__ import annotations

import contextlib
from collections.abc import Callable

import viser

from app.page.actions import Actions
from app.page.language import Notice
from app.page.layout import Layout
from app.page.robot_page import RobotPage
from app.page.texts import Texts


class PageFacade:
    """The page's side of a session: ``page``, ``texts``, ``notice``, ``call_soon`` and ``actions`` (its queue
    for the loop thread) are the session's."""

    page: RobotPage
    texts: Texts
    notice: Notice | None
    call_soon: Callable[[Callable[[], None]], None]
    actions: Actions

    def set_describe(self, on: bool) -> None:
        """The robot described in words under the status, or not (sent only while on)."""
        self.actions.put(lambda: self.page.controls.set_describe(on))

    def set_keys(self, on: bool) -> None:
        """This tab's single-key shortcuts on or off."""
        self.actions.put(lambda: self.page.controls.set_keys(on=on))

    def set_language(self, code: str, own: bool = True) -> None:
        """Show the page in the language ``code``: the student's own choice (a link, the dropdown), or
        (``own=False``) the class's, which a page whose student chose one keeps out of."""
        self.actions.put(lambda: self.page.set_language(code, own))

    # -- in the loop thread, or while the tab is built --
    def say(self, notice: Notice) -> None:
        """Show ``notice`` in the status, in the page's language."""
        self.notice = notice

    def locked(self, *folders: str) -> bool:
        """True if any of these panel folders (titles) is locked or hidden."""
        return self.page.controls.locked(*folders)

    def arrange(self, hidden: frozenset[str], locked: frozenset[str]) -> None:
        """Leave the ``hidden`` folders (titles) off the panel and lock the ``locked`` ones."""
        self.page.controls.arrange(hidden, locked)

    def allow_keys(self, allowed: bool, on: bool | None = None) -> None:
        """The single-key shortcuts allowed by the teacher or not (and ``on``: the tab's own choice)."""
        self.page.controls.set_keys(on=on, allowed=allowed)

    def add_tab(self, title: str, icon: viser.Icon) -> contextlib.AbstractContextManager[object]:
        """A tab of the side panel, to build into (``with session.add_tab(...):``)."""
        return self.page.add_tab(title, icon)

    def layout(self, gui: viser.GuiApi, camera: viser.CameraHandle | None = None) -> Layout:
        """The page's layout toggles (projector, phone) over this session's panel, built into ``gui``."""
        return self.page.layout(gui, self.call_soon, camera)

    def fold_side(self) -> None:
        """Fold the side panel to a rail."""
        self.page.side.minimize()

    @property
    def world(self) -> object:
        """The scene's root node that following shifts; a new object each time the scene is rebuilt."""
        return self.page.scene.overlays
