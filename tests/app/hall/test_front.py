"""The lecture hall's front: a new tab redirected to a shard with its link kept; the full class told so."""

from __future__ import annotations

import http.client
from urllib.parse import parse_qs, urlsplit

from app.classroom.scenario import Scenario, parse_scenario, scenario_link
from app.hall.front import Front, shard_location


def test_a_scenario_link_is_moved_to_the_shard_and_keeps_its_scenario() -> None:
    link = scenario_link(
        "http://10.0.0.5:8080", Scenario(values={"v_d": 0.8}, name="Ann B", locked=frozenset({"gait"}))
    )
    moved = shard_location(link.removeprefix("http://10.0.0.5:8080"), 8080, "10.0.0.5:8083")
    assert moved.startswith("http://10.0.0.5:8083/?")
    (socket,) = parse_qs(urlsplit(moved).query)["websocket"]
    assert urlsplit(socket).netloc == "10.0.0.5:8083"
    scenario, notices = parse_scenario(urlsplit(socket).query)
    assert notices == [] and scenario.name == "Ann B" and scenario.values == {"v_d": 0.8}
    assert scenario.locked == frozenset({"gait"})


def test_other_parameters_and_a_websocket_elsewhere_are_left_as_they_are() -> None:
    assert shard_location("/?lang=de&x=1", 8080, "h:8082") == "http://h:8082/?lang=de&x=1"
    elsewhere = shard_location("/?websocket=ws%3A//other%3A9999/", 8080, "h:8082")
    assert parse_qs(urlsplit(elsewhere).query)["websocket"] == ["ws://other:9999/"]


def get(port: int, path: str, language: str = "en") -> tuple[http.client.HTTPResponse, str]:
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=5)
    connection.request("GET", path, headers={"Accept-Language": language, "Host": f"localhost:{port}"})
    response = connection.getresponse()
    return response, response.read().decode()


def test_the_front_sends_a_tab_on_and_says_when_the_class_is_full() -> None:
    places: list[str | None] = ["localhost:8082", None]
    asked: list[str] = []

    def place(host: str) -> str | None:
        asked.append(host)
        return places.pop(0)

    front = Front("127.0.0.1", 0, place, max_tabs=30)
    try:
        sent, _ = get(front.port, "/?name=Ann")
        assert sent.status == 303 and sent.getheader("Location") == "http://localhost:8082/?name=Ann"
        full, page = get(front.port, "/", "de-DE,de;q=0.9")
        assert full.status == 503 and "Diese Klasse ist voll: alle 30 Plätze sind belegt." in page
        assert '<html lang="de">' in page
        assert get(front.port, "/favicon.ico")[0].status == 404  # not a tab: nothing placed
        assert asked == ["localhost", "localhost"]
    finally:
        front.stop()
